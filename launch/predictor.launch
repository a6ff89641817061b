<launch>
  <!-- The gohome predictor as a nodelet in a manager (or in a running manager: manager:=NAME,
       start_manager:=false). Parameters: config/predictor.yaml; args below override a few. -->
  <arg name="manager" default="gohome_manager"/>
  <arg name="start_manager" default="true"/>
  <arg name="config" default="$(find gohome)/config/predictor.yaml"/>
  <arg name="model_path" default=""  doc="weights file; empty: model_paths of the config"/>
  <!-- Empty args keep the config's value (each parameter has one default: the config's). -->
  <arg name="map_topic" default=""/>
  <arg name="tracks_topic" default=""/>
  <arg name="predictions_topic" default=""/>
  <arg name="map_frame" default="" doc="expected map frame (config: the map message's frame)"/>
  <arg name="lcm_url" default="" doc="empty: lcm_url of the config"/>
  <arg name="bond" default="true" doc="false in tests: a bonded loader can abort the nodelet manager at teardown"/>
  <arg name="extra_config" default="" doc="a second yaml loaded over the config (tests)"/>

  <arg name="bond_flag" value="$(eval '' if bond else '--no-bond')"/>

  <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)"
        args="manager" output="screen"/>

  <node pkg="nodelet" type="nodelet" name="predictor" output="screen"
        args="load gohome/PredictorNodelet $(arg manager) $(arg bond_flag)">
    <rosparam command="load" file="$(arg config)" subst_value="true"/>
    <rosparam if="$(eval extra_config != '')" command="load" file="$(arg extra_config)" subst_value="true"/>
    <rosparam if="$(eval model_path != '')" param="model_paths" subst_value="true">["$(arg model_path)"]</rosparam>
    <param if="$(eval map_topic != '')" name="map_topic" value="$(arg map_topic)"/>
    <param if="$(eval tracks_topic != '')" name="tracks_topic" value="$(arg tracks_topic)"/>
    <param if="$(eval predictions_topic != '')" name="predictions_topic" value="$(arg predictions_topic)"/>
    <param if="$(eval map_frame != '')" name="map_frame" value="$(arg map_frame)"/>
    <param if="$(eval lcm_url != '')" name="lcm_url" value="$(arg lcm_url)"/>
  </node>
</launch>
