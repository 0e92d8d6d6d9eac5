<?xml version="1.0" encoding="UTF-8"?>
<!--
  Weaving through a slot (paper, Method, "Weaving through slots"). The fingers cannot
  enter the 4.6 mm channel nor pass below the walls' tops, and a loosened grasp slides
  along the cable only on the board (above it the cable slips out under the fingertips),
  so the held span from the previous fixture is what goes into the channel: swing it
  aside on an arc about the previous fixture (the clamp's exit after the START; above
  the board after a peg, over its incoming cable), lower, loosen and slide along the
  cable on the board beside the slot to past its far end, radially from the previous
  fixture with T's x along the span (following it: the cable passes straight through
  the fingers; radial_slide false: parallel to the axis as before), grip, pull the span taut, lift over the walls and swing until the span passes
  the middle of the slot's mouth (the entry line from the previous fixture through the
  near end), lower onto the walls, move onto the slot's axis past its far end, pull it
  straight along the axis, and move down. A sudden in-plane torque means the cable hit a
  wall, so the robot wiggles horizontally (across the slot) while moving down until the
  torque clears, then descends straight again. Each wiggle is one retry; the number is
  bounded. At the bottom, pull along the axis again until taut (the descent leaves the
  span slack: the stiff cable arches up over the near end). Then a tug across the slot (8 mm): the walls of a seated cable resist it, felt
  as the tension along the cable rising over its tare; when it does not, a bounded redo
  (back onto the axis, straighten, descend, tug again).
-->
<root BTCPP_format="4">
  <BehaviorTree ID="slot">
    <Sequence name="slot">
      <PlanSlot fixture="{fixture}" prev_fixture="{prev_fixture}" start_pose="{start_pose}" route_arc_m="{route_arc_m}" raise="{raise}" swing_center="{swing_center}" swing_rad="{swing_rad}" low="{low}" ground="{ground}" aside="{aside}" beside="{beside}" lifted="{lifted}" mouth="{mouth}" touch="{touch}" align="{align}" down="{down}" wiggle_axis="{wiggle_axis}" away="{away}" along="{along}" board_height_m="{board_height_m}" lower_height_m="{lower_height_m}" swing_height_m="{swing_height_m}" wall_clearance_m="{wall_clearance_m}" finger_gap_m="{slide_width_m}" radial_slide="{radial_slide}" slide_yaw_fraction="{slide_yaw_fraction}" side_m="{side_m}" touch_height_m="{touch_height_m}" press_height_m="{press_height_m}" beyond_m="{beyond_m}"/>
      <CloseUntilGripForce name="grip firmly" force_n="{grip_force_n}"/>
      <MoveToPose name="up off the board" target="{raise}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveArc name="swing aside" center="{swing_center}" angle_rad="{swing_rad}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="onto the slide's line" target="{aside}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="down toward the board" target="{low}" speed_m_per_s="{move_speed_m_per_s}"/>
      <OpenUntilGripForce name="loosen" force_n="{release_force_n}" max_width_m="{slide_width_m}" beyond_m="{cage_margin_m}"/>
      <MoveToPose name="fingertips to the board" target="{ground}" speed_m_per_s="0.005"/>
      <MoveToPose name="slide beside the slot" target="{beside}" speed_m_per_s="{move_speed_m_per_s}"/>
      <CloseUntilGripForce name="grip again" force_n="{grip_force_n}"/>
      <ReactiveFallback name="pull the span taut">
        <TensionAbove name="taut" threshold_n="{tension_n}"/>
        <MoveLine name="pull away from the previous fixture" direction="{away}" distance_m="{pull_max_m}" speed_m_per_s="0.005"/>
      </ReactiveFallback>
      <MoveToPose name="up over the walls" target="{lifted}" speed_m_per_s="{move_speed_m_per_s}"/>
      <MoveToPose name="swing over the mouth" target="{mouth}" speed_m_per_s="{move_speed_m_per_s}"/>
      <ReactiveFallback name="lower onto the slot">
        <TorqueSpike name="cable meets the walls" sign="any" threshold_nm="{torque_spike_nm}"/>
        <MoveToPose name="down to the walls" target="{touch}" speed_m_per_s="0.01"/>
      </ReactiveFallback>
      <RetryUntilSuccessful name="seat, checked by a tug" num_attempts="{max_seat_attempts}">
        <Sequence name="seat">
          <MoveToPose name="onto the slot's axis" target="{align}" speed_m_per_s="0.01"/>
          <ReactiveFallback name="straighten along the axis">
            <TensionAbove name="taut along the axis" threshold_n="{straighten_tension_n}"/>
            <MoveLine name="pull along the axis" direction="{along}" distance_m="{pull_max_m}" speed_m_per_s="0.005"/>
          </ReactiveFallback>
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
          <ReactiveFallback name="taut at the bottom">
            <TensionAbove name="taut in the slot" threshold_n="{straighten_tension_n}"/>
            <MoveLine name="pull along the slot" direction="{along}" distance_m="{pull_max_m}" speed_m_per_s="0.005"/>
          </ReactiveFallback>
          <ReadTcpPose name="where the tug starts" pose="{seat_pose}"/>
          <ReadTension name="tare before the tug" tension_n="{tug_tare_n}"/>
          <ReactiveFallback name="tug across until the walls resist">
            <TensionAbove name="the walls resist" threshold_n="{seated_tension_n}" offset_n="{tug_tare_n}"/>
            <ForceFailure>
              <MoveLine name="tug across" direction="{wiggle_axis}" distance_m="{tug_m}" speed_m_per_s="{tug_speed_m_per_s}"/>
            </ForceFailure>
          </ReactiveFallback>
          <MoveToPose name="back onto the axis" target="{seat_pose}" speed_m_per_s="{tug_speed_m_per_s}"/>
        </Sequence>
      </RetryUntilSuccessful>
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
    <Action ID="OpenUntilGripForce">
      <MetadataFields><Metadata description="Opens the gripper slowly until the tactile grip force falls below a threshold, then stops."/></MetadataFields>
      <input_port name="force_n" type="double" default="0.3">Tactile grip force to fall below, N.</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.005">Finger speed, m/s (capped at the gripper&apos;s limit).</input_port>
      <input_port name="max_width_m" type="double" default="0.03">Width at which to give up opening, m.</input_port>
      <input_port name="step_m" type="double" default="0">Opening a step, m (0: open continuously).</input_port>
      <input_port name="settle_s" type="double" default="0.1">Wait after each step for the tactile reading, s.</input_port>
      <input_port name="beyond_m" type="double" default="0">Further opening once the grip is let go, m (a loose cage round the cable).</input_port>
    </Action>
    <Action ID="PlanSlot">
      <MetadataFields><Metadata description="Plans the slot primitive: the lift and swing aside about the previous fixture, the slide along the cable on the board beside the slot (radial from the previous fixture), the lift and swing over the walls until the span from the previous fixture passes the slot&apos;s mouth, the touch, the alignment onto the axis past the far end, the descent and the wiggle axis (across the slot, also the seated check&apos;s tug)."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot, in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture on the route, in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts (the hand-off, the cable taut from the previous fixture), in B.</input_port>
      <input_port name="route_arc_m" type="double" default="0">Planned route length from the clamp&apos;s exit to the previous fixture, m (zero: the previous fixture is the START, the span comes from the clamp&apos;s exit).</input_port>
      <input_port name="beyond_m" type="double" default="0.02">Distance of the TCP past the slot&apos;s far end, m.</input_port>
      <input_port name="board_height_m" type="double" default="0.001">TCP height of the slide on the board, m.</input_port>
      <input_port name="lower_height_m" type="double" default="0.006">TCP height the firmly held cable is lowered to before loosening, m.</input_port>
      <input_port name="swing_height_m" type="double" default="0.02">Least TCP height of the swing aside after a peg (over its incoming cable), m.</input_port>
      <input_port name="over_height_m" type="double" default="0.045">Least TCP height of the swing over the walls, m.</input_port>
      <input_port name="max_over_height_m" type="double" default="0.08">Greatest TCP height of the swing over the walls, m.</input_port>
      <input_port name="touch_height_m" type="double" default="0.02">TCP height where the cable meets the walls&apos; tops past the far end, m.</input_port>
      <input_port name="press_height_m" type="double" default="0.006">TCP height at the end of the descent, m.</input_port>
      <input_port name="wall_clearance_m" type="double" default="0.015">Clearance of the fingers from the walls on the slide, and of the span over the walls&apos; tops, m.</input_port>
      <input_port name="finger_gap_m" type="double" default="0.005">Finger opening while sliding, m.</input_port>
      <input_port name="radial_slide" type="bool" default="true">Whether the slide on the board runs radially from the previous fixture, T&apos;s x along it (else parallel to the slot&apos;s axis, side_m beside it, T&apos;s x along the axis).</input_port>
      <input_port name="slide_yaw_fraction" type="double" default="1">How far T&apos;s x turns from the slot&apos;s axis toward a radial slide&apos;s line, as a fraction of the angle between them (1: along the line).</input_port>
      <input_port name="side_m" type="double" default="0.04">Distance beside the slot&apos;s axis of a slide parallel to it, m.</input_port>
      <output_port name="raise" type="Pose3">The hand-off raised to the swing height, T&apos;s x along the span.</output_port>
      <output_port name="swing_center" type="Vector3">Where the held span comes from (the swing&apos;s centre), in B.</output_port>
      <output_port name="swing_rad" type="double">Angle of the swing aside about it, rad, counter-clockwise.</output_port>
      <output_port name="aside" type="Pose3">Where the swing aside ends: on the slide&apos;s line at the span&apos;s length, at the swing height, T&apos;s x along the line.</output_port>
      <output_port name="low" type="Pose3">The pose aside lowered to the lower height.</output_port>
      <output_port name="ground" type="Pose3">The pose aside lowered to the board.</output_port>
      <output_port name="beside" type="Pose3">Beside the slot, on the board, at the far point&apos;s distance from the previous fixture.</output_port>
      <output_port name="lifted" type="Pose3">Over the walls beside the slot, on the arc about the previous fixture.</output_port>
      <output_port name="mouth" type="Pose3">Over the walls where the span from the previous fixture passes the middle of the slot&apos;s near end.</output_port>
      <output_port name="touch" type="Pose3">The mouth pose lowered to the touch height.</output_port>
      <output_port name="align" type="Pose3">Past the far end on the slot&apos;s axis at the touch height, along the axis.</output_port>
      <output_port name="down" type="Pose3">Past the far end on the axis at the end of the descent.</output_port>
      <output_port name="wiggle_axis" type="Vector3">Horizontal axis across the slot, in B.</output_port>
      <output_port name="along" type="Vector3">Unit direction of the slot&apos;s axis away from the previous fixture, in B.</output_port>
      <output_port name="away" type="Vector3">Unit direction from the previous fixture to the pose beside the far end, in B (the pull that makes the span taut).</output_port>
    </Action>
    <Action ID="ReadTcpPose">
      <MetadataFields><Metadata description="Writes the measured TCP pose, in B, to a blackboard entry."/></MetadataFields>
      <output_port name="pose" type="Pose3">The measured TCP pose in B.</output_port>
    </Action>
    <Action ID="ReadTension">
      <MetadataFields><Metadata description="Writes the tension the pad feels now to a blackboard entry (a tare)."/></MetadataFields>
      <output_port name="tension_n" type="double">The shear along the cable now, N.</output_port>
    </Action>
    <Condition ID="TcpNear">
      <MetadataFields><Metadata description="Succeeds when the measured TCP is within a distance of a target position."/></MetadataFields>
      <input_port name="target" type="Pose3">Target pose in B (position compared).</input_port>
      <input_port name="tolerance_m" type="double" default="0.003">Distance, m.</input_port>
    </Condition>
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
    <SubTree ID="slot">
      <MetadataFields><Metadata description="Weaving: slide beside the slot on the board, swing the taut span over the walls through the slot&apos;s mouth, onto its axis past the far end, down; on an in-plane torque spike wiggle across the slot while moving down until the torque clears."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The slot's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="grip_force_n" type="double" default="2.0">Tactile grip force for a firm hold, N.</input_port>
      <input_port name="tension_n" type="double" default="1.0">Tension that ends the pull making the span from the previous fixture taut, N.</input_port>
      <input_port name="straighten_tension_n" type="double" default="2.0">Tension that ends the pull along the slot&apos;s axis straightening the span over it, N.</input_port>
      <input_port name="pull_max_m" type="double" default="0.02">Longest pull, m.</input_port>
      <input_port name="slide_width_m" type="double" default="0.005">Widest opening while sliding along the cable, m.</input_port>
      <input_port name="move_speed_m_per_s" type="double" default="0.01">Speed of the slide and the moves over the walls, m/s.</input_port>
      <input_port name="board_height_m" type="double" default="0.001">TCP height of the slide on the board, m.</input_port>
      <input_port name="lower_height_m" type="double" default="0.006">TCP height the firmly held cable is lowered to before loosening, m.</input_port>
      <input_port name="bottom_tolerance_m" type="double" default="0.003">How close above the end of the descent the TCP counts as at the bottom, m.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening, N.</input_port>
      <input_port name="torque_spike_nm" type="double" default="0.012">In-plane torque that means the cable hit a wall, N m.</input_port>
      <input_port name="torque_clear_nm" type="double" default="0.006">In-plane torque below which the collision is resolved, N m.</input_port>
      <input_port name="wiggle_amplitude_m" type="double" default="0.002">Sideways wiggle amplitude, m.</input_port>
      <input_port name="wiggle_descent_m" type="double" default="0.005">Longest descent while wiggling, m.</input_port>
      <input_port name="max_wiggles" type="int" default="6">Wiggles before giving up.</input_port>
      <input_port name="route_arc_m" type="double" default="0">Planned route length from the clamp&apos;s exit to the previous fixture, m (set by the assembly; zero after the START).</input_port>
      <input_port name="swing_height_m" type="double" default="0.02">Least TCP height of the swing aside after a peg (over its incoming cable; after the START it swings at the hand-off&apos;s height), m.</input_port>
      <input_port name="wall_clearance_m" type="double" default="0.015">Clearance of the fingers from the walls on the slide, and of the span over the walls&apos; tops, m.</input_port>
      <input_port name="tug_m" type="double" default="0.008">Length of the seated check&apos;s tug across the slot, m.</input_port>
      <input_port name="radial_slide" type="bool" default="true">Whether the slide on the board runs radially from the previous fixture (else parallel to the slot&apos;s axis).</input_port>
      <input_port name="side_m" type="double" default="0.04">Distance beside the slot&apos;s axis of a slide parallel to it, m.</input_port>
      <input_port name="slide_yaw_fraction" type="double" default="1">How far T&apos;s x turns from the slot&apos;s axis toward a radial slide&apos;s line, as a fraction of the angle between them.</input_port>
      <input_port name="seated_tension_n" type="double" default="0.35">Rise of the tension over its tare during the tug across that means the walls hold the cable (it is seated), N.</input_port>
      <input_port name="tug_speed_m_per_s" type="double" default="0.003">Speed of the tug across the slot, m/s.</input_port>
      <input_port name="max_seat_attempts" type="int" default="2">Seatings (straighten, descend, tug) before giving up.</input_port>
      <input_port name="touch_height_m" type="double" default="0.02">TCP height where the cable meets the walls&apos; tops past the far end, m.</input_port>
      <input_port name="press_height_m" type="double" default="0.006">TCP height at the end of the descent, m.</input_port>
      <input_port name="beyond_m" type="double" default="0.02">Distance of the TCP past the slot&apos;s far end, m.</input_port>
      <input_port name="cage_margin_m" type="double" default="0">Further opening once the loosened grip lets go, before the slide beside the slot, m (a loose cage round the cable).</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
