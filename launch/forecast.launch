<launch>
  <!-- The forecast node alone. Feed it lava_forecast/VentObservation on /vents (and optionally TerrainMap on
       /terrain); it publishes /forecast, /inundation, /terrain_map, /markers, /particles and /diagnostics.
       Every other parameter comes from config/forecast_node.yaml (see docs/ros_node.md). -->
  <arg name="dem_file" default="$(find lava_forecast)/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif"/>
  <arg name="backend" default="auto"/>
  <arg name="horizon" default="21600.0"/>
  <arg name="map_frame" default="map"/>
  <arg name="crs_frame" default="utm"/>        <!-- the DEM's CRS itself: tf2 parent of map_frame (docs/ros_node.md) -->
  <arg name="forecast_period" default="600.0"/>
  <arg name="use_sim_time" default="false"/>
  <arg name="threads" default="0"/>            <!-- solver/threads: 0 = all cores -->
  <!-- OpenMP threads that wait sleep (passive) rather than spin: the node shares its cores with rviz, drivers and
       the vent observer, and a spinning thread there costs a time slice per fork (docs/method.md). -->
  <arg name="omp_wait_policy" default="passive"/>
  <arg name="particle_spacing" default="0.0"/> <!-- solver/particle_spacing [m]: 0 = derived -->
  <arg name="output_dir" default=""/>          <!-- archive each forecast's files here, a folder per UTC start ("" = no) -->
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <node pkg="lava_forecast" type="forecast_node" name="forecast_node" output="screen">
    <env name="OMP_WAIT_POLICY" value="$(arg omp_wait_policy)"/>
    <rosparam command="load" file="$(find lava_forecast)/config/forecast_node.yaml"/>
    <param name="dem_file" value="$(arg dem_file)"/>
    <param name="backend" value="$(arg backend)"/>
    <param name="horizon" value="$(arg horizon)"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="crs_frame" value="$(arg crs_frame)"/>
    <param name="forecast_period" value="$(arg forecast_period)"/>
    <param name="solver/threads" value="$(arg threads)"/>
    <param name="solver/particle_spacing" value="$(arg particle_spacing)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
  </node>
</launch>
