<?xml version="1.0" encoding="UTF-8"?>
<!--
  Weaving through a slot (paper, Method, "Weaving through slots"): the fingers bring the
  held cable onto the slot's axis behind its near end (T's x along the axis, so the cable
  ahead of them runs over the channel) and move down; a sudden in-plane torque means the
  cable ahead hit a wall, so the robot wiggles horizontally (across the slot) while moving
  down until the torque clears, then descends straight again. Each wiggle is one retry;
  the number is bounded. The fingers cannot enter the channel nor pass below the walls'
  tops, and a loosened grasp does not slide along the cable above the board (it slips out
  under the fingertips), so they stay behind the slot.
-->
<root BTCPP_format="4">
  <BehaviorTree ID="slot">
    <Sequence name="slot">
      <PlanSlot fixture="{fixture}" prev_fixture="{prev_fixture}" start_pose="{start_pose}" entry="{entry}" down="{down}" wiggle_axis="{wiggle_axis}"/>
      <CloseUntilGripForce name="grip firmly" force_n="{grip_force_n}"/>
      <MoveToPose name="onto the slot's axis behind it" target="{entry}" speed_m_per_s="{move_speed_m_per_s}"/>
      <RetryUntilSuccessful name="descend, wiggling on torque" num_attempts="{max_wiggles}">
        <Fallback name="descend">
          <TcpNear name="at the bottom" target="{down}" tolerance_m="{bottom_tolerance_m}"/>
          <ReactiveSequence name="straight down">
            <Inverter>
              <TorqueSpike name="cable hits a wall" sign="any" threshold_nm="{torque_spike_nm}"/>
            </Inverter>
            <MoveToPose name="down into the slot" target="{down}" speed_m_per_s="0.01"/>
          </ReactiveSequence>
          <ForceFailure>
            <ReactiveFallback name="wiggle until the torque clears">
              <Inverter>
                <TorqueSpike name="torque still there" sign="any" threshold_nm="{torque_clear_nm}"/>
              </Inverter>
              <MoveLine name="wiggle down" direction="0;0;-1" distance_m="{wiggle_descent_m}" speed_m_per_s="0.005" wiggle_axis="{wiggle_axis}" wiggle_amplitude_m="{wiggle_amplitude_m}" wiggle_frequency_hz="2"/>
            </ReactiveFallback>
          </ForceFailure>
        </Fallback>
      </RetryUntilSuccessful>
      <OpenUntilGripForce name="let go" force_n="{release_force_n}"/>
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
    <Action ID="OpenUntilGripForce">
      <MetadataFields><Metadata description="Opens the gripper slowly until the tactile grip force falls below a threshold, then stops."/></MetadataFields>
      <input_port name="force_n" type="double" default="0.3">Tactile grip force to fall below, N.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.005">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
      <input_port name="max_width_m" type="double" default="0.03">Width at which to give up opening, m.</input_port>
    </Action>
    <Action ID="PlanSlot">
      <MetadataFields><Metadata description="Plans the slot primitive: the entry on the slot&apos;s axis behind its near end (at the hand-off&apos;s height, along the axis), the descent there and the wiggle axis across the slot."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot, in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture on the route, in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts (the hand-off, the cable taut from the previous fixture), in B.</input_port>
      <input_port name="entry_gap_m" type="double" default="0.025">Distance of the TCP before the slot&apos;s near end on its axis where the fingers hold the cable, m.</input_port>
      <input_port name="press_height_m" type="double" default="0.006">TCP height at the end of the descent, m.</input_port>
      <output_port name="entry" type="Pose3">TCP pose on the slot&apos;s axis before its near end, at the hand-off&apos;s height, along the axis.</output_port>
      <output_port name="down" type="Pose3">TCP pose at the end of the descent, before the near end.</output_port>
      <output_port name="wiggle_axis" type="Vector3">Horizontal axis across the slot, in B.</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <Condition ID="TcpNear">
      <MetadataFields><Metadata description="Succeeds when the measured TCP is within a distance of a target position."/></MetadataFields>
      <input_port name="target" type="Pose3">Target pose in B (position compared).</input_port>
      <input_port name="tolerance_m" type="double" default="0.003">Distance, m.</input_port>
    </Condition>
    <Condition ID="TorqueSpike">
      <MetadataFields><Metadata description="Succeeds while the in-plane torque of the given sign, or its rate, exceeds a threshold."/></MetadataFields>
      <input_port name="threshold_nm" type="double" default="0.004">Torque, N m.</input_port>
      <input_port name="rate_threshold_nm_per_s" type="double" default="inf">Torque rate, N m/s (inf: ignore the rate).</input_port>
      <input_port name="sign" type="std::string" default="any">ccw (positive on screen), cw, or any.</input_port>
    </Condition>
    <SubTree ID="slot">
      <MetadataFields><Metadata description="Weaving: onto the slot&apos;s axis behind it, down; on an in-plane torque spike wiggle across the slot while moving down until the torque clears."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="grip_force_n" type="double" default="2.0">Tactile grip force for a firm hold, N.</input_port>
      <input_port name="move_speed_m_per_s" type="double" default="0.01">Speed of the move onto the slot&apos;s axis behind it, m/s.</input_port>
      <input_port name="bottom_tolerance_m" type="double" default="0.003">How close above the end of the descent the TCP counts as at the bottom, m.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="torque_spike_nm" type="double" default="0.012">In-plane torque that means the cable hit a wall, N m.</input_port>
      <input_port name="torque_clear_nm" type="double" default="0.006">In-plane torque below which the collision is resolved, N m.</input_port>
      <input_port name="wiggle_amplitude_m" type="double" default="0.002">Sideways wiggle amplitude, m.</input_port>
      <input_port name="wiggle_descent_m" type="double" default="0.005">Longest descent while wiggling, m.</input_port>
      <input_port name="max_wiggles" type="int" default="6">Wiggles before giving up.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
