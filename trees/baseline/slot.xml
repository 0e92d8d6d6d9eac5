<?xml version="1.0" encoding="UTF-8"?>
<!--
  Baseline without tactile sensing (paper, Section V): the slot trajectory generated
  analytically from the slot's pose, run open loop. Open, go down where the previous primitive
  ended and close on the cable (the gripper's force-limited grasp, no tactile condition), rise above the walls, move
  above the point past the slot's far end on its axis (so the span from the previous
  fixture lies over the channel), descend straight to the channel's height and let go.
  No wiggle, no torque condition, no check that the cable is seated. Numbers from [baseline.slot].
-->
<root BTCPP_format="4">
  <BehaviorTree ID="slot">
    <Sequence name="slot, open loop">
      <PlanBaselineSlot fixture="{fixture}" start_pose="{start_pose}" hover_height_m="{hover_height_m}" press_height_m="{press_height_m}" beyond_m="{beyond_m}" grasp_height_m="{grasp_height_m}" reach="{reach}" lift="{lift}" above="{above}" down="{down}"/>
      <GripperMoveTo name="open" width_m="{open_width_m}"/>
      <MoveToPose name="down to the cable" target="{reach}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <GripperGrasp name="close on the cable" force_n="{grasp_force_n}"/>
      <MoveToPose name="up above the walls" target="{lift}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="above the slot, along its axis" target="{above}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="straight down into the channel" target="{down}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <GripperMoveTo name="let go" width_m="{open_width_m}"/>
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
    <Action ID="PlanBaselineSlot">
      <MetadataFields><Metadata description="Open-loop slot: up to the hover height, above the point past the slot on its axis, down to the channel."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot, in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts, in B.</input_port>
      <input_port name="hover_height_m" type="double" default="0.035">TCP height above the slot&apos;s walls, m.</input_port>
      <input_port name="press_height_m" type="double" default="0.006">TCP height at the end of the descent, m.</input_port>
      <input_port name="beyond_m" type="double" default="0.03">TCP&apos;s distance past the slot&apos;s far end along its axis, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.00075">TCP (fingertip) height of the grasp where the primitive starts, m.</input_port>
      <output_port name="reach" type="Pose3">The start pose at the grasp height.</output_port>
      <output_port name="lift" type="Pose3">The start pose raised to the hover height.</output_port>
      <output_port name="above" type="Pose3">TCP pose above, past the slot on its axis.</output_port>
      <output_port name="down" type="Pose3">TCP pose at the end of the descent.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <SubTree ID="slot">
      <MetadataFields><Metadata description="Open-loop slot (baseline without tactile sensing): grasp, above the slot along its axis, straight down to the channel, let go."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="hover_height_m" type="double" default="0.035">TCP height above the walls, m.</input_port>
      <input_port name="press_height_m" type="double" default="0.006">TCP height at the end of the descent, m.</input_port>
      <input_port name="beyond_m" type="double" default="0.03">TCP's distance past the slot's far end, m.</input_port>
      <input_port name="grasp_height_m" type="double" default="0.00075">TCP (fingertip) height of the grasp where the primitive starts, m.</input_port>
      <input_port name="grasp_force_n" type="double" default="5.0">Gripper grasp force, N.</input_port>
      <input_port name="open_width_m" type="double" default="0.02">Finger opening to let go, m.</input_port>
      <input_port name="move_speed_m_per_s" type="double" default="0.03">TCP speed above the board, m/s.</input_port>
      <input_port name="descend_speed_m_per_s" type="double" default="0.01">TCP speed of the descent, m/s.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
