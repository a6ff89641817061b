<launch>
  <!-- The demo (scripts/demo.sh, `make demo`): map_loader and scenario_player play a scenario in
       sim time, the predictor predicts, demo_evaluator scores the predictions at eval_time
       against the tracks that follow, writes a PNG and ends the launch. -->
  <arg name="map_file"/>
  <arg name="tracks_file"/>
  <arg name="model_path"/>
  <arg name="output_png"/>
  <arg name="weights_note" default=""/>
  <arg name="eval_time" default="3.0" doc="sim time of the evaluated predictions (s)"/>
  <arg name="rate" default="2.0" doc="playback speed"/>
  <arg name="time_offset" default="1.0"/>
  <arg name="rviz" default="false" doc="true: also start RViz with rviz/gohome.rviz (needs the rviz package)"/>
  <param name="/use_sim_time" value="true"/>

  <node pkg="gohome" type="map_loader" name="map_loader" output="screen">
    <param name="file" value="$(arg map_file)"/>
  </node>
  <node pkg="gohome" type="scenario_player" name="scenario_player" output="screen">
    <param name="file" value="$(arg tracks_file)"/>
    <param name="sensor_frame" value="odom"/>
    <rosparam param="sensor_pose">[30.0, -20.0, 0.5]</rosparam>
    <param name="rate" value="$(arg rate)"/>
    <param name="subscribers" value="2"/>  <!-- predictor and evaluator -->
    <param name="time_offset" value="$(arg time_offset)"/>
  </node>
  <include file="$(find gohome)/launch/predictor.launch">
    <arg name="model_path" value="$(arg model_path)"/>
    <arg name="extra_config" value="$(find gohome)/config/demo.yaml"/>
  </include>
  <node pkg="gohome" type="demo_evaluator" name="demo_evaluator" output="screen" required="true">
    <param name="eval_time" value="$(eval float(eval_time) + float(time_offset))"/>
    <param name="output_png" value="$(arg output_png)"/>
    <param name="weights_note" value="$(arg weights_note)"/>
    <remap from="heatmap" to="gohome/predictions/heatmap"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find gohome)/rviz/gohome.rviz"/>
</launch>
