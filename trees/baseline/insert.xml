<?xml version="1.0" encoding="UTF-8"?>
<!--
  Baseline without tactile sensing (paper, Section V): the insertion trajectory generated
  analytically and run open loop. Open the fingers, grasp the plug where the cable's
  length along the planned route puts it (no tactile search for the overmould), assumed
  lying face up; lift, turn it to point down and move above the socket, descend straight
  by the receptacle's depth, release. No contact condition, no exploration, no flip.
  Numbers from [baseline.insert].
-->
<root BTCPP_format="4">
  <BehaviorTree ID="insert">
    <Sequence name="insert, open loop">
      <PlanBaselineInsert fixture="{fixture}" prev_fixture="{prev_fixture}" start_pose="{start_pose}" route_arc_m="{route_arc_m}" grasp_from_rear_m="{grasp_from_rear_m}" grasp_height_m="{grasp_height_m}" approach_height_m="{approach_height_m}" hover_m="{hover_m}" board_margin_m="{board_margin_m}" clear="{clear}" grasp_above="{grasp_above}" grasp="{grasp}" lift="{lift}" above="{above}" descend_m="{descend_m}"/>
      <GripperMoveTo name="release the cable" width_m="{open_width_m}"/>
      <MoveToPose name="up clear" target="{clear}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="above the expected plug" target="{grasp_above}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="down to the plug" target="{grasp}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <GripperGrasp name="grasp the overmould" force_n="{grasp_force_n}"/>
      <MoveToPose name="lift" target="{lift}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <MoveToPose name="above the socket, plug down" target="{above}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveLine name="straight down by the depth" direction="0;0;-1" distance_m="{descend_m}" speed_m_per_s="{insert_speed_m_per_s}"/>
      <GripperMoveTo name="release the plug" width_m="{open_width_m}"/>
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
    <Action ID="MoveLine">
      <MetadataFields><Metadata description="Moves the TCP along a straight line from where it is, optionally wiggling sideways."/></MetadataFields>
      <input_port name="direction" type="Vector3">Direction of travel in B (normalised).</input_port>
      <input_port name="distance_m" type="double">Length of the line, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.02">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="wiggle_axis" type="Vector3" default="0;0;0">Sideways wiggle direction in B (zero: no wiggle).</input_port>
      <input_port name="wiggle_amplitude_m" type="double" default="0">Wiggle amplitude, m.</input_port>
      <input_port name="wiggle_frequency_hz" type="double" default="2">Wiggle frequency, Hz (lowered to keep under the speed limit).</input_port>
      <input_port name="tolerance_m" type="double" default="0.001">How close the measured TCP must come to the end of the path, m.</input_port>
      <input_port name="settle_timeout_s" type="double" default="1.0">How long to wait at the end for the TCP to arrive before failing, s.</input_port>
    </Action>
    <Action ID="MoveToPose">
      <MetadataFields><Metadata description="Moves the TCP in a straight line to a pose, turning it on the way."/></MetadataFields>
      <input_port name="target" type="Pose3">TCP pose to reach, in B.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.03">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="angular_speed_rad_per_s" type="double" default="0.3">Angular TCP speed, rad/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="tolerance_m" type="double" default="0.001">How close the measured TCP must come to the end of the path, m.</input_port>
      <input_port name="settle_timeout_s" type="double" default="1.0">How long to wait at the end for the TCP to arrive before failing, s.</input_port>
    </Action>
    <Action ID="PlanBaselineInsert">
      <MetadataFields><Metadata description="Open-loop insertion: the plug where the cable&apos;s length along the planned route puts it, the grasp, the pose above the socket with the plug turned down."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket, in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture on the route, in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts (the hand-off), in B.</input_port>
      <input_port name="route_arc_m" type="double">Planned route length from the clamp&apos;s exit to the previous fixture, m.</input_port>
      <input_port name="grasp_from_rear_m" type="double" default="0.010">Grasp centre&apos;s distance from the overmould&apos;s rear face along the plug, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.00075">TCP (fingertip) height at the grasp, m.</input_port>
      <input_port name="approach_height_m" type="double" default="0.08">TCP height above the grasp, and of the lift, m.</input_port>
      <input_port name="hover_m" type="double" default="0.015">Height of the plug&apos;s tip above the connector&apos;s top before descending, m.</input_port>
      <input_port name="board_margin_m" type="double" default="0.03">The expected plug stays this far inside the board&apos;s edges, m.</input_port>
      <output_port name="clear" type="Pose3">The start pose raised to the approach height.</output_port>
      <output_port name="grasp_above" type="Pose3">TCP pose above the expected plug.</output_port>
      <output_port name="grasp" type="Pose3">TCP pose at the grasp across the overmould.</output_port>
      <output_port name="lift" type="Pose3">TCP pose after lifting the plug.</output_port>
      <output_port name="above" type="Pose3">TCP pose above the socket, plug turned down.</output_port>
      <output_port name="descend_m" type="double">Straight descent into the socket, m.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <SubTree ID="insert">
      <MetadataFields><Metadata description="Open-loop insertion (baseline without tactile sensing): grasp the plug where it is expected, turn it down above the socket, descend straight."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The socket's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B (the socket itself).</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="route_arc_m" type="double" default="0">Planned route length from the clamp's exit to the previous fixture, m (set by the assembly).</input_port>
      <input_port name="open_width_m" type="double" default="0.03">Finger opening to release and before the grasp, m.</input_port>
      <input_port name="grasp_from_rear_m" type="double" default="0.010">Grasp centre from the overmould's rear face, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.00075">TCP (fingertip) height at the grasp, m.</input_port>
      <input_port name="approach_height_m" type="double" default="0.08">TCP height above the plug and of the lift, m.</input_port>
      <input_port name="hover_m" type="double" default="0.015">Plug tip's height above the connector before descending, m.</input_port>
      <input_port name="board_margin_m" type="double" default="0.03">The expected plug stays this far inside the board, m.</input_port>
      <input_port name="grasp_force_n" type="double" default="10.0">Gripper grasp force on the overmould, N.</input_port>
      <input_port name="move_speed_m_per_s" type="double" default="0.05">TCP speed above the board, m/s.</input_port>
      <input_port name="descend_speed_m_per_s" type="double" default="0.01">TCP speed down to the plug and up, m/s.</input_port>
      <input_port name="insert_speed_m_per_s" type="double" default="0.005">TCP speed of the descent into the socket, m/s.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
