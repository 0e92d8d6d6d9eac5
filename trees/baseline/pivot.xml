<?xml version="1.0" encoding="UTF-8"?>
<!--
  Baseline without tactile sensing (paper, Section V): the pivot trajectory generated
  analytically from the peg's pose, its neighbours and the wrap direction, run open loop
  with the fingers closed to a fixed width round the cable (no force, no tactile
  condition) and their tips just above the board. Go down where the previous primitive
  ended, beside the peg (on the side that leaves it on the cable's left for CCW), past
  it, then circle the peg's axis by the planned angle in the wrap's direction. No tactile condition: nothing checks
  that the cable met the peg or stayed in the fingers. Numbers from [baseline.pivot].
-->
<root BTCPP_format="4">
  <BehaviorTree ID="pivot">
    <Sequence name="pivot, open loop">
      <PlanBaselinePivot fixture="{fixture}" prev_fixture="{prev_fixture}" next_fixture="{next_fixture}" wrap="{wrap}" start_pose="{start_pose}" before_m="{before_m}" past_m="{past_m}" side_offset_m="{side_offset_m}" height_m="{height_m}" wrap_extra_rad="{wrap_extra_rad}" down="{down}" beside="{beside}" past="{past}" peg_center="{peg_center}" wrap_rad="{wrap_rad}"/>
      <GripperMoveTo name="close round the cable" width_m="{slide_width_m}"/>
      <MoveToPose name="down to the board" target="{down}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <MoveToPose name="beside the peg" target="{beside}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="past the peg" target="{past}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveArc name="circle the peg" center="{peg_center}" angle_rad="{wrap_rad}" speed_m_per_s="{wrap_speed_m_per_s}" rotate_tool="true"/>
      <ReadTcpPose name="hand-off" pose="{end_pose}"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="GripperMoveTo">
      <MetadataFields><Metadata description="Moves the fingers to a width."/></MetadataFields>
      <input_port name="width_m" type="double">Opening between the fingers, m.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.05">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
    </Action>
    <Action ID="MoveArc">
      <MetadataFields><Metadata description="Moves the TCP along a circular arc about a vertical axis."/></MetadataFields>
      <input_port name="center" type="Vector3">A point on the arc&apos;s vertical axis, in B (z ignored).</input_port>
      <input_port name="angle_rad" type="double">Angle to turn, rad, counter-clockwise seen from above.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.02">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="angular_speed_rad_per_s" type="double" default="0.3">Angular TCP speed, rad/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="rotate_tool" type="bool" default="true">Whether the tool turns with the arc.</input_port>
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
    <Action ID="PlanBaselinePivot">
      <MetadataFields><Metadata description="Open-loop pivot: down at the start, waypoints beside and past the peg, and the circle about it."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The peg, in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture on the route, in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture on the route, in B.</input_port>
      <input_port name="wrap" type="std::string">ccw or cw.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts, in B.</input_port>
      <input_port name="before_m" type="double" default="0.03">First waypoint&apos;s distance before the peg along the incoming direction, m.</input_port>
      <input_port name="past_m" type="double" default="0.03">Second waypoint&apos;s distance past the peg along the incoming direction, m.</input_port>
      <input_port name="side_offset_m" type="double" default="0.03">Waypoints&apos; distance beside the peg, on the side the cable passes, m.</input_port>
      <input_port name="height_m" type="double" default="0.00075">TCP (fingertip) height at the waypoints and on the circle, m.</input_port>
      <input_port name="wrap_extra_rad" type="double" default="0.3">Angle circled past the outgoing direction, rad.</input_port>
      <output_port name="down" type="Pose3">The start pose at the waypoints&apos; height.</output_port>
      <output_port name="beside" type="Pose3">TCP pose beside the peg, before it.</output_port>
      <output_port name="past" type="Pose3">TCP pose beside the peg, past it.</output_port>
      <output_port name="peg_center" type="Vector3">The peg&apos;s axis, in B.</output_port>
      <output_port name="wrap_rad" type="double">Signed angle to circle the peg, rad.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <SubTree ID="pivot">
      <MetadataFields><Metadata description="Open-loop pivot (baseline without tactile sensing): the fingers round the cable, past the peg, then circle it by the planned angle."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The peg's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="wrap" type="std::string">ccw or cw.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="before_m" type="double" default="0.03">First waypoint before the peg along the incoming direction, m.</input_port>
      <input_port name="past_m" type="double" default="0.03">Second waypoint past the peg along the incoming direction, m.</input_port>
      <input_port name="side_offset_m" type="double" default="0.03">Waypoints' distance beside the peg, m.</input_port>
      <input_port name="height_m" type="double" default="0.00075">TCP (fingertip) height at the waypoints and on the circle, m.</input_port>
      <input_port name="slide_width_m" type="double" default="0.005">Finger opening round the cable, m.</input_port>
      <input_port name="descend_speed_m_per_s" type="double" default="0.01">TCP speed down to the board, m/s.</input_port>
      <input_port name="wrap_extra_rad" type="double" default="0.3">Angle circled past the outgoing direction, rad.</input_port>
      <input_port name="move_speed_m_per_s" type="double" default="0.03">TCP speed to the waypoints, m/s.</input_port>
      <input_port name="wrap_speed_m_per_s" type="double" default="0.015">TCP speed on the circle, m/s.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
