<launch>
  <!-- The soak test (scripts/soak.sh): the predictor nodelet under the soak driver's load.
       soak_driver is required: when it ends, everything stops. -->
  <arg name="out_prefix"/>
  <arg name="extra_config" doc="overrides of config/predictor.yaml (soak.sh writes threads etc.)"/>
  <arg name="recordings" doc="YAML list of [track_file, map_file] pairs"/>
  <arg name="agents" default="100"/>
  <arg name="duration" default="1800"/>
  <arg name="map_swap_period" default="300"/>
  <arg name="tf_gap_period" default="120"/>
  <arg name="bad_burst_period" default="60"/>

  <include file="$(find gohome)/launch/predictor.launch">
    <arg name="extra_config" value="$(arg extra_config)"/>
    <arg name="bond" value="false"/>
  </include>
  <node pkg="gohome" type="soak_driver" name="soak_driver" output="screen" required="true">
    <rosparam param="recordings" subst_value="true">$(arg recordings)</rosparam>
    <param name="agents" value="$(arg agents)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="map_swap_period" value="$(arg map_swap_period)"/>
    <param name="tf_gap_period" value="$(arg tf_gap_period)"/>
    <param name="bad_burst_period" value="$(arg bad_burst_period)"/>
    <param name="out_prefix" value="$(arg out_prefix)"/>
  </node>
</launch>
