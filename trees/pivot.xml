<?xml version="1.0" encoding="UTF-8"?>
<!--
  Pivoting around a peg (paper, Method, "Pivoting around pegs"), from the hand-off a
  few centimetres before the peg with the cable taut in the fingers: grip firmly and
  go down, so the held cable runs under the cap; loosen to a sliding grip and slide
  beside the peg on the side the cable passes (the cable runs through the fingers, so
  there is cable enough to wind on); then move round the peg on a circle in the wrap's
  sense, T's x kept along the cable, until the cable meets the shaft, felt as the
  tension rising in the pad (the peg found by touch), and on round past the outgoing
  direction, the circle's radius a closed loop on that tension. Then grip firmly and
  check by touch that the wrap holds: a short pull away from the peg must meet
  resistance. The hand-off leaves the cable gripped and taut from the peg toward the
  next fixture (the next primitive slides on from there).
-->
<root BTCPP_format="4">
  <BehaviorTree ID="pivot">
    <Sequence name="pivot">
      <PlanPivot fixture="{fixture}" prev_fixture="{prev_fixture}" next_fixture="{next_fixture}" wrap="{wrap}" start_pose="{start_pose}" orbit_radius_m="{orbit_radius_m}" orbit_height_m="{orbit_height_m}" wrap_extra_rad="{wrap_extra_rad}" incoming_clearance_m="{incoming_clearance_m}" always_cross="{always_cross}" low_pose="{low_pose}" beside_pose="{beside_pose}" peg_center="{peg_center}" cable_from="{cable_from}" away="{away}" over_away="{over_away}"/>
      <CloseUntilGripForce name="grip firmly" force_n="{grip_force_n}"/>
      <MoveToPose name="down under the cap" target="{low_pose}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <OpenUntilGripForce name="loosen" force_n="{release_force_n}" max_width_m="{cage_width_m}" beyond_m="{cage_margin_m}"/>
      <MoveToPose name="slide beside the peg" target="{beside_pose}" speed_m_per_s="{slide_speed_m_per_s}"/>
      <CloseUntilGripForce name="grip beside the peg" force_n="{grip_force_n}"/>
      <OpenUntilGripForce name="loosen to wrap" force_n="{release_force_n}" max_width_m="{slide_width_m}"/>
      <ReactiveFallback name="round until the peg is felt">
        <TensionAbove name="peg contact" threshold_n="{peg_tension_n}"/>
        <ForceFailure>
          <WrapAboutPeg name="round toward the peg" center="{peg_center}" cable_from="{cable_from}" until="{away}" wrap="{wrap}" speed_m_per_s="{wrap_speed_m_per_s}"/>
        </ForceFailure>
      </ReactiveFallback>
      <WrapAboutPeg name="wrap about the peg" center="{peg_center}" cable_from="{cable_from}" until="{away}" wrap="{wrap}" speed_m_per_s="{wrap_speed_m_per_s}"/>
      <CloseUntilGripForce name="grip to cross" force_n="{grip_force_n}"/>
      <MoveLine name="up over the incoming cable" direction="0;0;1" distance_m="{cross_lift_m}" speed_m_per_s="{descend_speed_m_per_s}"/>
      <WrapAboutPeg name="wrap over the incoming cable" center="{peg_center}" cable_from="{cable_from}" until="{over_away}" wrap="{wrap}" speed_m_per_s="{wrap_speed_m_per_s}" tension_n="{wrap_tension_n}" radius_gain_m_per_s_per_n="{radius_gain_m_per_s_per_n}" min_radius_m="{min_radius_m}" max_radius_m="{max_radius_m}"/>
      <ReactiveFallback name="down beyond it until it presses">
        <ContactForceAbove name="presses on something" threshold_n="{press_force_n}"/>
        <MoveLine name="down beyond it" direction="0;0;-1" distance_m="{cross_lift_m}" speed_m_per_s="{descend_speed_m_per_s}"/>
      </ReactiveFallback>
      <CloseUntilGripForce name="grip to check" force_n="{grip_force_n}"/>
      <ReactiveFallback name="pull until the wrap resists">
        <TensionAbove name="resists" threshold_n="{check_tension_n}"/>
        <ForceFailure>
          <MoveLine name="pull away from the peg" direction="{over_away}" distance_m="{check_pull_m}" speed_m_per_s="{pull_speed_m_per_s}"/>
        </ForceFailure>
      </ReactiveFallback>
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
    <Condition ID="ContactForceAbove">
      <MetadataFields><Metadata description="Succeeds while the force the arm&apos;s wrist sensor measures (its magnitude) exceeds a threshold: the tool pressing on something, well before the protective stop."/></MetadataFields>
      <input_port name="threshold_n" type="double" default="10.0">Wrist force, N.</input_port>
    </Condition>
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
    <Action ID="PlanPivot">
      <MetadataFields><Metadata description="Plans the pivot primitive: down at the hand-off, beside the peg on the cable&apos;s side, and the wrap about the peg."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The peg, in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture on the route, in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture on the route, in B.</input_port>
      <input_port name="wrap" type="std::string">ccw or cw.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the primitive starts (the hand-off), in B.</input_port>
      <input_port name="orbit_radius_m" type="double" default="0.035">Distance of the TCP from the peg&apos;s axis beside it and while wrapping, m.</input_port>
      <input_port name="orbit_height_m" type="double" default="0.004">TCP height while wrapping (the held cable under the cap), m.</input_port>
      <input_port name="wrap_extra_rad" type="double" default="0.4">Angle wrapped past the outgoing direction, rad.</input_port>
      <input_port name="incoming_clearance_m" type="double" default="0.018">Least distance of the TCP from the incoming cable&apos;s centreline where the wrap ends, m.</input_port>
      <input_port name="always_cross" type="bool" default="false">Whether the wrap always goes on over the incoming cable (a hitch that holds once the far side is slack), else only when the extra angle reaches it.</input_port>
      <output_port name="low_pose" type="Pose3">The hand-off, down at the wrapping height.</output_port>
      <output_port name="beside_pose" type="Pose3">TCP pose beside the peg, T&apos;s x along the cable.</output_port>
      <output_port name="peg_center" type="Vector3">The peg&apos;s axis, in B.</output_port>
      <output_port name="cable_from" type="Vector3">Where the held cable comes from (the previous fixture), in B.</output_port>
      <output_port name="away" type="Vector3">Unit direction from the peg where the low wrap ends (past the outgoing way, short of the incoming cable), in B.</output_port>
      <output_port name="over_away" type="Vector3">Unit direction from the peg where the wrap ends after crossing over the incoming cable, in B.</output_port>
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
    <Action ID="WrapAboutPeg">
      <MetadataFields><Metadata description="Moves the fingers round a peg on a circle whose radius keeps the felt tension, T&apos;s x along the cable (straight from where it comes from, then tangent from the shaft)."/></MetadataFields>
      <input_port name="center" type="Vector3">The peg&apos;s axis, in B (z ignored).</input_port>
      <input_port name="cable_from" type="Vector3">Where the held cable comes from, in B (z ignored).</input_port>
      <input_port name="until" type="Vector3">Direction from the peg, in B, at which the turn ends.</input_port>
      <input_port name="wrap" type="std::string">The wrap&apos;s sense: ccw or cw (seen from above).</input_port>
      <input_port name="speed_m_per_s" type="double" default="0.02">Linear TCP speed, m/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="angular_speed_rad_per_s" type="double" default="0.3">Angular speed about the peg, rad/s (capped at the spec&apos;s limit).</input_port>
      <input_port name="tension_n" type="double" default="0.5">Tension the radius loop keeps, N.</input_port>
      <input_port name="radius_gain_m_per_s_per_n" type="double" default="0">Radial speed per newton of tension error, m/s/N (0: a fixed radius).</input_port>
      <input_port name="min_radius_m" type="double" default="0.028">Smallest radius (the fingers clear of the cap), m.</input_port>
      <input_port name="max_radius_m" type="double" default="0.045">Largest radius, m.</input_port>
      <input_port name="tolerance_m" type="double" default="0.001">How close the measured TCP must come to the end of the path, m.</input_port>
      <input_port name="settle_timeout_s" type="double" default="1.0">How long to wait at the end for the TCP to arrive before failing, s.</input_port>
    </Action>
    <SubTree ID="pivot">
      <MetadataFields><Metadata description="Pivoting: down with the cable under the cap, slide beside the peg, round it until the cable is felt against the shaft and on past the outgoing direction keeping the tension, then a pull that must meet resistance."/></MetadataFields>
      <input_port name="fixture" type="Pose2D">The peg's pose in B.</input_port>
      <input_port name="prev_fixture" type="Pose2D">The previous fixture's pose in B.</input_port>
      <input_port name="next_fixture" type="Pose2D">The next fixture's pose in B.</input_port>
      <input_port name="wrap" type="std::string">ccw or cw.</input_port>
      <input_port name="start_pose" type="Pose3">TCP pose where the previous primitive ended, in B.</input_port>
      <output_port name="end_pose" type="Pose3">TCP pose where this primitive ends, in B.</output_port>
      <input_port name="grip_force_n" type="double" default="2.0">Tactile grip force for a firm hold, N.</input_port>
      <input_port name="release_force_n" type="double" default="0.3">Tactile grip force that ends loosening to the sliding grip, N.</input_port>
      <input_port name="slide_width_m" type="double" default="0.005">Widest opening of the sliding grip, m.</input_port>
      <input_port name="cage_width_m" type="double" default="0.005">Widest opening for the slide beside the peg, m.</input_port>
      <input_port name="cage_margin_m" type="double" default="0">Further opening once the loosened grip lets go, for the slide beside the peg, m (a loose cage round the cable).</input_port>
      <input_port name="orbit_radius_m" type="double" default="0.04">Distance of the TCP from the peg&apos;s axis beside it and while wrapping, m.</input_port>
      <input_port name="orbit_height_m" type="double" default="0.0005">TCP height while wrapping, m.</input_port>
      <input_port name="wrap_extra_rad" type="double" default="1.2">Angle wrapped past the outgoing direction, rad.</input_port>
      <input_port name="incoming_clearance_m" type="double" default="0.018">Least distance of the TCP from the incoming cable&apos;s centreline where the wrap ends, m.</input_port>
      <input_port name="always_cross" type="bool" default="false">Whether the wrap always goes on over the incoming cable (a hitch that holds once the far side is slack), else only when the extra angle reaches it.</input_port>
      <input_port name="cross_lift_m" type="double" default="0.008">How far the firmly gripped cable is raised to cross over the incoming cable, m.</input_port>
      <input_port name="descend_speed_m_per_s" type="double" default="0.01">Speed going down at the hand-off, m/s.</input_port>
      <input_port name="slide_speed_m_per_s" type="double" default="0.01">Speed of the slide beside the peg, m/s.</input_port>
      <input_port name="wrap_speed_m_per_s" type="double" default="0.01">TCP speed round the peg, m/s.</input_port>
      <input_port name="peg_tension_n" type="double" default="0.8">Tension that shows the cable against the shaft, N.</input_port>
      <input_port name="wrap_tension_n" type="double" default="1.0">Tension the radius loop keeps while the gripped cable winds over the incoming one, N.</input_port>
      <input_port name="radius_gain_m_per_s_per_n" type="double" default="0.01">Radial speed per newton of tension error while wrapping, m/s/N.</input_port>
      <input_port name="min_radius_m" type="double" default="0.028">Smallest wrapping radius, m.</input_port>
      <input_port name="max_radius_m" type="double" default="0.045">Largest wrapping radius, m.</input_port>
      <input_port name="press_force_n" type="double" default="10.0">Wrist force that ends the descent beyond the incoming cable (the fingers on it), N.</input_port>
      <input_port name="check_tension_n" type="double" default="0.8">Tension a checking pull must meet, N.</input_port>
      <input_port name="check_pull_m" type="double" default="0.01">Longest checking pull, m.</input_port>
      <input_port name="pull_speed_m_per_s" type="double" default="0.005">Checking pull speed, m/s.</input_port>
    </SubTree>
  </TreeNodesModel>
</root>
