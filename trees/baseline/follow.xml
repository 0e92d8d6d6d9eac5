<?xml version="1.0" encoding="UTF-8"?>
<!--
  Baseline without tactile sensing (paper, Section V): the follow trajectory generated
  analytically from the task's fixture poses and run open loop. Open the fingers, go down
  round the cable where it leaves the clamp (its first centimetres are straight), grasp
  it with a fixed force, open to a fixed width just inside the cable's diameter (a light
  sliding grip, no tactile condition) and slide along the straight line toward the next
  fixture with the fingertips just above the board, stopping clear of it with the cable
  between the fingers for the next primitive. Numbers are this subtree's ports, set from
  trees/params.toml [baseline.follow].
-->
<root BTCPP_format="4">
  <BehaviorTree ID="follow">
    <Sequence name="follow, open loop">
      <PlanBaselineFollow fixture="{fixture}" next_fixture="{next_fixture}" grasp_past_exit_m="{grasp_past_exit_m}" grasp_height_m="{grasp_height_m}" approach_height_m="{approach_height_m}" stop_short_m="{stop_short_m}" grasp_above="{grasp_above}" grasp="{grasp}" target="{target}"/>
      <GripperMoveTo name="open" width_m="{open_width_m}"/>
      <MoveToPose name="above the clamp's exit" target="{grasp_above}" speed_m_per_s="{approach_speed_m_per_s}"/>
      <MoveToPose name="down to the cable" target="{grasp}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <GripperGrasp name="grasp the cable" force_n="{grasp_force_n}"/>
      <GripperMoveTo name="loosen to the sliding width" width_m="{slide_width_m}"/>
      <MoveToPose name="slide toward the next fixture" target="{target}" speed_m_per_s="{pull_speed_m_per_s}"/>
      <ReadTcpPose name="hand-off" pose="{end_pose}"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="GripperGrasp">
      <MetadataFields><Metadata description="Closes the fingers with a force limit and succeeds when the gripper reports it holds a part (no tactile condition)."/></MetadataFields>
      <input_port name="force_n" type="double" default="5.0">Grasp force, N (clamped to the gripper&apos;s 5 to 80 N).</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.05">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
    </Action>
    <Action ID="GripperMoveTo">
      <MetadataFields><Metadata description="Moves the fingers to a width."/></MetadataFields>
      <input_port name="width_m" type="double">Opening between the fingers, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.05">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
    </Action>
    <Action ID="MoveToPose">
      <MetadataFields><Metadata description="Moves the TCP in a straight line to a pose, turning it on the way."/></MetadataFields>
      <input_port name="target" type="Pose3">TCP pose to reach, in B.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.03">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="angular_speed_rad_per_s" type="double" default="0.3">Angular TCP speed, rad/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="tolerance_m" type="double" default="0.001">How close the measured TCP must come to the end of the path, m.</input_port>
      <input_port name="settle_timeout_s" type="double" default="1.0">How long to wait at the end for the TCP to arrive before failing, s.</input_port>
    </Action>
    <Action ID="PlanBaselineFollow">
      <MetadataFields><Metadata description="Open-loop follow: the fingers round the cable at the clamp&apos;s exit and the straight slide toward the next fixture."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The START clamp, in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture on the route, in B.</input_port>
      <input_port name="grasp_past_exit_m" type="double" default="0.015">Where the fingers go down round the cable, past the clamp&apos;s cable exit along its +x, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.00075">TCP (fingertip) height at the cable and during the slide, m.</input_port>
      <input_port name="approach_height_m" type="double" default="0.05">TCP height above the grasp before descending, m.</input_port>
      <input_port name="stop_short_m" type="double" default="0.06">How far before the next fixture&apos;s centre the slide ends, m.</input_port>
      <output_port name="grasp_above" type="Pose3">TCP pose above the grasp point.</output_port>
      <output_port name="grasp" type="Pose3">TCP pose at the grasp point.</output_port>
      <output_port name="target" type="Pose3">TCP pose where the slide ends.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <SubTree ID="follow">
      <MetadataFields><Metadata description="Open-loop cable following from a START fixture (baseline without tactile sensing): the fingers round the cable at the clamp's exit, slide straight toward the next fixture."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The fixture's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B (the fixture itself for the first entry).</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="open_width_m" type="double" default="0.02">Finger opening before the grasp, m.</input_port>
      <input_port name="grasp_past_exit_m" type="double" default="0.015">Grasp point past the clamp's cable exit, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.00075">TCP (fingertip) height at the grasp, m.</input_port>
      <input_port name="approach_height_m" type="double" default="0.05">TCP height above the grasp before descending, m.</input_port>
      <input_port name="stop_short_m" type="double" default="0.06">Distance before the next fixture's centre where the pull ends, m.</input_port>
      <input_port name="grasp_force_n" type="double" default="5.0">Force of the grasp on the cable, N.</input_port>
      <input_port name="slide_width_m" type="double" default="0.005">Finger opening round the cable during the slide, m.</input_port>
      <input_port name="approach_speed_m_per_s" type="double" default="0.05">TCP speed to the approach pose, m/s.</input_port>
      <input_port name="descend_speed_m_per_s" type="double" default="0.01">TCP speed down to the grasp, m/s.</input_port>
      <input_port name="pull_speed_m_per_s" type="double" default="0.02">TCP speed of the slide, m/s.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
