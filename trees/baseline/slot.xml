<?xml version="1.0" encoding="UTF-8"?>
<!--
  Baseline without tactile sensing (paper, Section V): the slot trajectory generated
  analytically from the slot's pose, run open loop with the cable held from the previous
  primitive. Rise above the walls, move above the point past the slot's far end on its
  axis (so the span from the previous fixture lies over the channel), descend straight to
  the channel's height. No wiggle, no torque condition, no check that the cable is seated;
  the cable stays held for the next primitive. Numbers from [baseline.slot].
-->
<root BTCPP_format="4">
  <BehaviorTree ID="slot">
    <Sequence name="slot, open loop">
      <PlanBaselineSlot fixture="{fixture}" start_pose="{start_pose}" hover_height_m="{hover_height_m}" press_height_m="{press_height_m}" beyond_m="{beyond_m}" lift="{lift}" above="{above}" down="{down}"/>
      <MoveToPose name="up above the walls" target="{lift}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="above the slot, along its axis" target="{above}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="straight down into the channel" target="{down}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <ReadTcpPose name="hand-off" pose="{end_pose}"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="MoveToPose">
      <MetadataFields><Metadata description="Moves the TCP in a straight line to a pose, turning it on the way."/></MetadataFields>
      <input_port name="target" type="Pose3">TCP pose to reach, in B.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.03">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="angular_speed_rad_per_s" type="double" default="0.3">Angular TCP speed, rad/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="tolerance_m" type="double" default="0.001">How close the measured TCP must come to the end of the path, m.</input_port>
      <input_port name="settle_timeout_s" type="double" default="1.0">How long to wait at the end for the TCP to arrive before failing, s.</input_port>
    </Action>
    <Action ID="PlanBaselineSlot">
      <MetadataFields><Metadata description="Open-loop slot: up to the hover height, above the point past the slot on its axis, down to the channel."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot, in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts, in B.</input_port>
      <input_port name="hover_height_m" type="double" default="0.035">TCP height above the slot&apos;s walls, m.</input_port>
      <input_port name="press_height_m" type="double" default="0.006">TCP height at the end of the descent, m.</input_port>
      <input_port name="beyond_m" type="double" default="0.03">TCP&apos;s distance past the slot&apos;s far end along its axis, m.</input_port>
      <output_port name="lift" type="Pose3">The start pose raised to the hover height.</output_port>
      <output_port name="above" type="Pose3">TCP pose above, past the slot on its axis.</output_port>
      <output_port name="down" type="Pose3">TCP pose at the end of the descent.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <SubTree ID="slot">
      <MetadataFields><Metadata description="Open-loop slot (baseline without tactile sensing): above the slot along its axis, then straight down to the channel."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="hover_height_m" type="double" default="0.035">TCP height above the walls, m.</input_port>
      <input_port name="press_height_m" type="double" default="0.006">TCP height at the end of the descent, m.</input_port>
      <input_port name="beyond_m" type="double" default="0.03">TCP's distance past the slot's far end, m.</input_port>
      <input_port name="move_speed_m_per_s" type="double" default="0.03">TCP speed above the board, m/s.</input_port>
      <input_port name="descend_speed_m_per_s" type="double" default="0.01">TCP speed of the descent, m/s.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
