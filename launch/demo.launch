<launch>
  <!-- Demo: the forecast node on Mount St Helens and the scripted observer replaying
       config/scenarios/st_helens.yaml (time_scale scenario seconds per second). rviz:=true opens rviz. -->
  <arg name="dem_file" default="$(find lava_forecast)/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.tif"/>
  <arg name="backend" default="auto"/>
  <arg name="horizon" default="21600.0"/>
  <arg name="map_frame" default="map"/>
  <arg name="forecast_period" default="600.0"/>
  <arg name="scenario" default="$(find lava_forecast)/config/scenarios/st_helens.yaml"/>
  <arg name="time_scale" default="60.0"/>
  <arg name="rviz" default="false"/>
  <include file="$(find lava_forecast)/launch/forecast.launch">
    <arg name="dem_file" value="$(arg dem_file)"/>
    <arg name="backend" value="$(arg backend)"/>
    <arg name="horizon" value="$(arg horizon)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="forecast_period" value="$(arg forecast_period)"/>
  </include>
  <node pkg="lava_forecast" type="vent_observer.py" name="vent_observer" output="screen">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="time_scale" value="$(arg time_scale)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find lava_forecast)/config/rviz/forecast.rviz"/>
</launch>
