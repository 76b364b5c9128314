<launch>
  <!-- Demo: the forecast node on Mount St Helens and the scripted observer replaying
       config/scenarios/st_helens.yaml (time_scale scenario seconds per second of ROS time). The defaults are
       sized for a 2-core CPU: the scenario (3 h) takes 90 s, each forecast looks 30 min ahead with 30 m
       particles, a run takes about 2-3 minutes. rviz:=true opens rviz; exit_when_done:=true (scripts/demo)
       stops everything after the first forecast that follows the scenario's last observation. bag:=FILE.bag
       records what the observer sends (vents, terrain) into FILE.bag (data/bags/README.md). -->
  <arg name="dem_file" default="$(find lava_forecast)/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif"/>
  <arg name="backend" default="auto"/>
  <arg name="horizon" default="1800.0"/>
  <arg name="map_frame" default="map"/>
  <arg name="crs_frame" default="utm"/>
  <arg name="forecast_period" default="60.0"/>
  <arg name="threads" default="0"/>
  <arg name="particle_spacing" default="30.0"/>
  <arg name="output_dir" default=""/>
  <arg name="scenario" default="$(find lava_forecast)/config/scenarios/st_helens.yaml"/>
  <arg name="time_scale" default="120.0"/>
  <arg name="report" default="true"/>
  <arg name="exit_when_done" default="false"/>
  <arg name="rviz" default="false"/>
  <arg name="bag" default=""/>
  <include file="$(find lava_forecast)/launch/forecast.launch">
    <arg name="dem_file" value="$(arg dem_file)"/>
    <arg name="backend" value="$(arg backend)"/>
    <arg name="horizon" value="$(arg horizon)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="crs_frame" value="$(arg crs_frame)"/>
    <arg name="forecast_period" value="$(arg forecast_period)"/>
    <arg name="threads" value="$(arg threads)"/>
    <arg name="particle_spacing" value="$(arg particle_spacing)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
  </include>
  <node pkg="lava_forecast" type="vent_observer.py" name="vent_observer" output="screen"
        required="$(arg exit_when_done)">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="time_scale" value="$(arg time_scale)"/>
    <param name="report" value="$(arg report)"/>
    <param name="exit_when_done" value="$(arg exit_when_done)"/>
  </node>
  <node if="$(eval arg('bag') != '')" pkg="rosbag" type="record" name="record_inputs"
        args="--output-name=$(arg bag) /vents /terrain"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find lava_forecast)/config/rviz/forecast.rviz"/>
</launch>
