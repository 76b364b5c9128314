<launch>
  <!-- The forecast node alone. Feed it lava_forecast/VentObservation on /vents (and optionally TerrainMap on
       /terrain); it publishes /forecast, /inundation, /terrain_map, /markers, /particles and /diagnostics. -->
  <arg name="dem_file" default="$(find lava_forecast)/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif"/>
  <arg name="backend" default="auto"/>
  <arg name="horizon" default="21600.0"/>
  <arg name="map_frame" default="map"/>
  <arg name="forecast_period" default="600.0"/>
  <arg name="use_sim_time" default="false"/>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <node pkg="lava_forecast" type="forecast_node" name="forecast_node" output="screen">
    <rosparam command="load" file="$(find lava_forecast)/config/forecast_node.yaml"/>
    <param name="dem_file" value="$(arg dem_file)"/>
    <param name="backend" value="$(arg backend)"/>
    <param name="horizon" value="$(arg horizon)"/>
    <param name="map_frame" value="$(arg map_frame)"/>
    <param name="forecast_period" value="$(arg forecast_period)"/>
  </node>
</launch>
