<?xml version="1.0" encoding="UTF-8"?>
<!--
  Pivoting around a peg (paper, Method, "Pivoting around pegs"): follow the cable to a
  waypoint by the peg; tilt back and move down until the tactile signal shows the cable
  touching the board (a clockwise torque, as when the cable's rear hits a fixture from the
  top), tucking it under the cap; sweep on a circle centred at the start position until
  the cable meets the peg (its tension rises); then move on a circle about the peg in the
  wrap direction. The cable must stay in the fingers throughout (a reactive guard), and a
  descent that never finds the board backs up and tries once more.
-->
<root BTCPP_format="4">
  <BehaviorTree ID="pivot">
    <Sequence name="pivot">
      <PlanPivot fixture="{fixture}" prev_fixture="{prev_fixture}" next_fixture="{next_fixture}" wrap="{wrap}" start_pose="{start_pose}" waypoint="{waypoint}" tilt_pose="{tilt_pose}" sweep_center="{sweep_center}" sweep_rad="{sweep_rad}" peg_center="{peg_center}" wrap_rad="{wrap_rad}"/>
      <SubTree ID="follow_to" name="follow to the peg" target="{waypoint}" _autoremap="true"/>
      <CloseUntilGripForce name="grip firmly" force_n="{grip_force_n}"/>
      <ReactiveSequence name="holding the cable">
        <Inverter>
          <ContactLost name="cable lost"/>
        </Inverter>
        <Sequence name="tuck and wrap">
          <MoveToPose name="tilt back" target="{tilt_pose}"/>
          <RetryUntilSuccessful name="find the board" num_attempts="2">
            <Fallback name="descend or back up">
              <ReactiveFallback name="down until board contact">
                <TorqueSpike name="board contact" sign="cw" threshold_nm="{board_torque_nm}"/>
                <ForceFailure>
                  <MoveLine name="down" direction="0;0;-1" distance_m="{descend_m}" speed_m_per_s="0.01"/>
                </ForceFailure>
              </ReactiveFallback>
              <ForceFailure>
                <MoveToPose name="back up" target="{tilt_pose}"/>
              </ForceFailure>
            </Fallback>
          </RetryUntilSuccessful>
          <ReactiveFallback name="sweep until peg contact">
            <TensionAbove name="peg contact" threshold_n="{peg_tension_n}"/>
            <ForceFailure>
              <MoveArc name="sweep about the start" center="{sweep_center}" angle_rad="{sweep_rad}" rotate_tool="true"/>
            </ForceFailure>
          </ReactiveFallback>
          <MoveArc name="wrap about the peg" center="{peg_center}" angle_rad="{wrap_rad}" rotate_tool="true"/>
        </Sequence>
      </ReactiveSequence>
      <ReadTcpPose name="hand-off" pose="{end_pose}"/>
    </Sequence>
  </BehaviorTree>

  <TreeNodesModel>
    <Action ID="CloseUntilGripForce">
      <MetadataFields><Metadata description="Closes the gripper slowly until the tactile grip force exceeds a threshold, then holds."/></MetadataFields>
      <input_port name="force_n" type="double" default="1.5">Tactile grip force to exceed, N.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.01">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
      <input_port name="grasp_force_n" type="double" default="5.0">Force limit of the gripper&apos;s grasp, N (5 to 80).</input_port>
      <input_port name="settle_s" type="double" default="0.2">How long to wait for the tactile force once the gripper holds, s.</input_port>
    </Action>
    <Condition ID="ContactLost">
      <MetadataFields><Metadata description="Succeeds when nothing touches the pad (or the contact is smaller than an area)."/></MetadataFields>
      <input_port name="min_area_m2" type="double" default="0">Smallest contact area that still counts, m^2.</input_port>
    </Condition>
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
    <Action ID="PlanPivot">
      <MetadataFields><Metadata description="Plans the pivot primitive: the waypoint by the peg, the tilt, the sweep about the start and the wrap about the peg."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The peg, in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture on the route, in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture on the route, in B.</input_port>
      <input_port name="wrap" type="std::string">ccw or cw.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts (the hand-off), in B.</input_port>
      <input_port name="approach_m" type="double" default="0.03">Waypoint&apos;s distance past the peg along the incoming direction, m.</input_port>
      <input_port name="side_offset_m" type="double" default="0.02">Waypoint&apos;s distance beside the peg, on the side the cable passes, m.</input_port>
      <input_port name="height_m" type="double" default="0.03">TCP height at the waypoint, m.</input_port>
      <input_port name="tilt_rad" type="double" default="0.3">Backward tilt about the tool&apos;s y before descending, rad.</input_port>
      <input_port name="sweep_max_rad" type="double" default="0.8">Largest sweep about the start before the cable must meet the peg, rad.</input_port>
      <input_port name="wrap_extra_rad" type="double" default="0.3">Angle wrapped past the outgoing direction, rad.</input_port>
      <output_port name="waypoint" type="Pose3">TCP pose by the peg.</output_port>
      <output_port name="tilt_pose" type="Pose3">The waypoint, tilted back.</output_port>
      <output_port name="sweep_center" type="Vector3">Centre of the sweep (the start position), in B.</output_port>
      <output_port name="sweep_rad" type="double">Signed sweep angle, rad.</output_port>
      <output_port name="peg_center" type="Vector3">The peg&apos;s axis, in B.</output_port>
      <output_port name="wrap_rad" type="double">Signed wrap angle about the peg, rad.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <Condition ID="TensionAbove">
      <MetadataFields><Metadata description="Succeeds while the shear along the cable (its tension, or a push along it) exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="0.8">Tension above the tare, N.</input_port>
      <input_port name="offset_n" type="double" default="0">Tare subtracted first (from ReadTension), N.</input_port>
    </Condition>
    <Condition ID="TorqueSpike">
      <MetadataFields><Metadata description="Succeeds while the in-plane torque of the given sign, or its rate, exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_nm" type="double" default="0.004">Torque, N m.</input_port>
      <input_port name="rate_threshold_nm_per_s" type="double" default="inf">Torque rate, N m/s (inf: ignore the rate).</input_port>
      <input_port name="sign" type="std::string" default="any">ccw (positive on screen), cw, or any.</input_port>
    </Condition>
    <SubTree ID="pivot">
      <MetadataFields><Metadata description="Pivoting: follow to a waypoint by the peg, tilt back and tuck the cable under the cap, sweep until it meets the peg, wrap it around in the given direction."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The peg's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="wrap" type="std::string">ccw or cw.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="grip_force_n" type="double" default="2.0">Tactile grip force for a firm hold, N.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="tension_n" type="double" default="0.8">Tension that ends a pull, N.</input_port>
      <input_port name="step_m" type="double" default="0.03">Longest slide a cycle, m.</input_port>
      <input_port name="max_cycles" type="int" default="20">Regrasp cycles before giving up.</input_port>
      <input_port name="board_torque_nm" type="double" default="0.003">Clockwise torque that shows the cable on the board, N m.</input_port>
      <input_port name="descend_m" type="double" default="0.03">Longest descent looking for the board, m.</input_port>
      <input_port name="peg_tension_n" type="double" default="1.2">Tension that shows the cable against the peg, N.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
