//! Every number of `shared/board-spec.md` (task board spec v1), in SI units.
//!
//! This module is the one place in the code that holds them. Where the spec is
//! silent, the value chosen is marked `(choice)` and explained in the docs.

/// Board: the top surface, frame B at its lower-left corner.
pub mod board {
    /// Extent along B's x axis, m.
    pub const SIZE_X_M: f64 = 0.60;
    /// Extent along B's y axis, m.
    pub const SIZE_Y_M: f64 = 0.45;
    /// Thickness of the board below z = 0, m (choice: a 12 mm aluminium plate).
    pub const THICKNESS_M: f64 = 0.012;
    /// sRGB colour of the board's top.
    pub const COLOUR: [u8; 3] = [45, 45, 45];
}

/// The robot base frame R relative to the board.
pub mod base {
    /// Position of B's origin in R, m (axes parallel).
    pub const BOARD_ORIGIN_IN_BASE_M: [f64; 3] = [-0.30, 0.15, 0.00];
}

/// The nominal camera mount. Scenes carry their own transform; this is only the
/// nominal value the simulator perturbs.
pub mod camera_mount {
    /// Nominal position of C's origin in B, m. C looks straight down:
    /// C x = B x, C y = -B y, C z = -B z.
    pub const ORIGIN_IN_BOARD_M: [f64; 3] = [0.30, 0.225, 0.85];
}

/// START: the cable clamp.
pub mod start {
    /// Half extents of the box in F, m.
    pub const HALF_EXTENTS_M: [f64; 3] = [0.020, 0.015, 0.0125];
    /// Height of the box, m.
    pub const HEIGHT_M: f64 = 0.025;
    /// Where the cable leaves the clamp, in F, m; it heads +x.
    pub const CABLE_EXIT_IN_FIXTURE_M: [f64; 3] = [0.020, 0.0, 0.002];
    /// sRGB colour.
    pub const COLOUR: [u8; 3] = [40, 90, 220];
    /// Footprint aspect ratio seen by PCA.
    pub const PCA_RATIO: f64 = 1.33;
}

/// PIVOT: a peg with a cap.
pub mod pivot {
    /// Shaft radius, m.
    pub const SHAFT_RADIUS_M: f64 = 0.006;
    /// Shaft top (cap bottom), m.
    pub const SHAFT_HEIGHT_M: f64 = 0.036;
    /// Cap radius, m.
    pub const CAP_RADIUS_M: f64 = 0.012;
    /// Cap top, m.
    pub const CAP_TOP_M: f64 = 0.040;
    /// sRGB colour.
    pub const COLOUR: [u8; 3] = [235, 200, 30];
    /// Footprint aspect ratio seen by PCA.
    pub const PCA_RATIO: f64 = 1.0;
}

/// SLOT: a channel between two walls along local x.
pub mod slot {
    /// Half length of the walls along x, m.
    pub const HALF_LENGTH_M: f64 = 0.025;
    /// Wall height, m.
    pub const WALL_HEIGHT_M: f64 = 0.025;
    /// Inner face of a wall, |y|, m (the channel is 0.0046 wide).
    pub const WALL_INNER_Y_M: f64 = 0.0023;
    /// Outer face of a wall, |y|, m.
    pub const WALL_OUTER_Y_M: f64 = 0.0120;
    /// Channel floor height, m.
    pub const FLOOR_Z_M: f64 = 0.005;
    /// Depth of the chamfer at the channel's top, m.
    pub const CHAMFER_DEPTH_M: f64 = 0.003;
    /// Width of the channel at the very top of the chamfer, m.
    pub const CHAMFER_TOP_WIDTH_M: f64 = 0.010;
    /// sRGB colour.
    pub const COLOUR: [u8; 3] = [215, 40, 40];
    /// Footprint aspect ratio seen by PCA.
    pub const PCA_RATIO: f64 = 2.08;
}

/// CONNECTOR: a USB-A socket, inserted from the top.
pub mod connector {
    /// Half extents of the housing in F (x, y) and its height, m.
    pub const HALF_EXTENTS_M: [f64; 2] = [0.015, 0.010];
    /// Housing height, m.
    pub const HEIGHT_M: f64 = 0.025;
    /// Receptacle opening along x, m.
    pub const RECEPTACLE_X_M: f64 = 0.0125;
    /// Receptacle opening along y, m.
    pub const RECEPTACLE_Y_M: f64 = 0.0051;
    /// Receptacle depth, m.
    pub const RECEPTACLE_DEPTH_M: f64 = 0.012;
    /// The contact tongue's section: along x (the opening's full length) and
    /// along y, m. It fills the opening's -y side (USB-A is keyed).
    pub const TONGUE_SECTION_M: [f64; 2] = [0.0125, 0.0018];
    /// The tongue's top lies this far below the housing's top face; it runs
    /// down to the receptacle's bottom, m.
    pub const TONGUE_TOP_BELOW_FACE_M: f64 = 0.001;
    /// sRGB colour.
    pub const COLOUR: [u8; 3] = [40, 170, 70];
    /// Footprint aspect ratio seen by PCA.
    pub const PCA_RATIO: f64 = 1.5;
}

/// The cable and its plug.
pub mod cable {
    /// Length from the clamp exit to the plug, m.
    pub const LENGTH_M: f64 = 1.00;
    /// Diameter, m.
    pub const DIAMETER_M: f64 = 0.0040;
    /// Linear density, kg/m.
    pub const LINEAR_DENSITY_KG_PER_M: f64 = 0.025;
    /// Nominal bending stiffness EI, N m^2.
    pub const BENDING_STIFFNESS_NOMINAL_NM2: f64 = 5e-4;
    /// Range the bending stiffness is drawn from per trial, N m^2.
    pub const BENDING_STIFFNESS_RANGE_NM2: (f64, f64) = (2e-4, 1e-3);
    /// Torsional stiffness GJ as a multiple of EI.
    pub const TORSION_OVER_BENDING: f64 = 0.75;
    /// Friction coefficient against the board, drawn per trial.
    pub const FRICTION_BOARD_RANGE: (f64, f64) = (0.3, 0.5);
    /// Friction coefficient against fixtures, drawn per trial.
    pub const FRICTION_FIXTURE_RANGE: (f64, f64) = (0.2, 0.4);
    /// Friction coefficient against the gel pad and finger, drawn per trial.
    pub const FRICTION_FINGER_RANGE: (f64, f64) = (0.8, 1.2);
    /// sRGB colour.
    pub const COLOUR: [u8; 3] = [240, 240, 240];
    /// Longest rod segment the simulator may use, m.
    pub const MAX_SEGMENT_M: f64 = 0.007;
    /// Nominal yield curvature: a bend tighter than this takes a partial
    /// permanent set (with hardening beyond it), 1/m.
    pub const YIELD_CURVATURE_NOMINAL_PER_M: f64 = 100.0;
    /// Range the yield curvature is drawn from per trial, 1/m.
    pub const YIELD_CURVATURE_RANGE_PER_M: (f64, f64) = (50.0, 150.0);
    /// Springback check: the free end is wrapped this far round a pivot shaft, rad
    /// (165 degrees).
    pub const SPRINGBACK_CHECK_WRAP_RAD: f64 = 165.0 * std::f64::consts::PI / 180.0;
    /// Springback check: centreline curvature of the wrap round the shaft, 1/m.
    pub const SPRINGBACK_CHECK_CURVATURE_PER_M: f64 = 125.0;
    /// Springback check: time after letting go at which the kept turn is read, s.
    pub const SPRINGBACK_CHECK_AFTER_S: f64 = 3.0;
    /// Springback check: the fraction of the turn a nominal cable keeps lies in
    /// this range.
    pub const SPRINGBACK_CHECK_KEPT_FRACTION: (f64, f64) = (0.05, 0.40);
}

/// The USB-A plug at the cable's free end.
pub mod plug {
    /// Metal shell: width (x in the receptacle), thickness (y), length, m.
    pub const SHELL_SIZE_M: [f64; 3] = [0.0120, 0.0045, 0.012];
    /// Overmould: width, thickness, length, m.
    pub const OVERMOULD_SIZE_M: [f64; 3] = [0.016, 0.008, 0.020];
    /// Mass of the whole plug, kg.
    pub const MASS_KG: f64 = 0.010;
    /// Shell colour.
    pub const SHELL_COLOUR: [u8; 3] = [190, 190, 190];
    /// Overmould colour.
    pub const OVERMOULD_COLOUR: [u8; 3] = [30, 30, 30];
    /// Clearance a side along the receptacle's x, m.
    pub const CLEARANCE_X_M: f64 = 0.00025;
    /// Clearance a side along the receptacle's y, m.
    pub const CLEARANCE_Y_M: f64 = 0.00030;
    /// The contact carrier fills the shell's half on this side of its y axis
    /// (+1: the +y half); the other half is open for the receptacle's tongue.
    pub const CARRIER_SIDE_Y: f64 = 1.0;
}

/// The UR5e arm.
pub mod arm {
    /// Fastest pose-streaming rate, Hz.
    pub const MAX_STREAM_RATE_HZ: f64 = 500.0;
    /// Linear TCP speed the primitives stay under, m/s.
    pub const MAX_LINEAR_SPEED_M_PER_S: f64 = 0.10;
    /// Angular TCP speed the primitives stay under, rad/s.
    pub const MAX_ANGULAR_SPEED_RAD_PER_S: f64 = 0.5;
    /// Repeatability, m (one sigma of the reached pose).
    pub const REPEATABILITY_M: f64 = 0.00003;
    /// Contact force above which the arm stops protectively, N (choice: the
    /// UR5e's default force limit for a collaborative cell is 150 N; a cable
    /// cell uses the tighter 50 N).
    pub const PROTECTIVE_STOP_FORCE_N: f64 = 50.0;
}

/// The volume the TCP may move in, in B (choice: the board's footprint up to
/// 0.30 m above it; the spec names the board's volume without a height).
pub mod workspace {
    /// Lower corner of the TCP's allowed box in B, m.
    pub const TCP_MIN_IN_BOARD_M: [f64; 3] = [0.0, 0.0, 0.0];
    /// Upper corner of the TCP's allowed box in B, m.
    pub const TCP_MAX_IN_BOARD_M: [f64; 3] = [0.60, 0.45, 0.30];
}

/// The WSG-50 gripper.
pub mod gripper {
    /// Smallest width, m.
    pub const MIN_WIDTH_M: f64 = 0.0;
    /// Largest width, m.
    pub const MAX_WIDTH_M: f64 = 0.110;
    /// Fastest finger speed, m/s.
    pub const MAX_SPEED_M_PER_S: f64 = 0.42;
    /// Smallest grip force, N.
    pub const MIN_FORCE_N: f64 = 5.0;
    /// Largest grip force, N.
    pub const MAX_FORCE_N: f64 = 80.0;
    /// Grip force error, a fraction of the command (uniform, +-).
    pub const FORCE_ERROR_FRACTION: f64 = 0.05;
}

/// The GelSight fingertip sensor.
pub mod tactile {
    /// Image width, px.
    pub const WIDTH_PX: u32 = 320;
    /// Image height, px.
    pub const HEIGHT_PX: u32 = 240;
    /// Pad resolution, m per pixel.
    pub const M_PER_PX: f64 = 0.0000625;
    /// Frame rate, Hz.
    pub const FRAME_RATE_HZ: f64 = 60.0;
    /// Latency from exposure to delivery, s.
    pub const LATENCY_S: f64 = 0.075;
    /// Marker grid: columns (along image x) and rows.
    pub const MARKER_GRID: (u32, u32) = (9, 7);
    /// Marker pitch, m.
    pub const MARKER_PITCH_M: f64 = 0.0020;
    /// Marker radius, m.
    pub const MARKER_RADIUS_M: f64 = 0.0005;
    /// Pixel noise, grey levels (one sigma).
    pub const PIXEL_NOISE_SIGMA: f64 = 3.0;
    /// Marker centre jitter, px (one sigma).
    pub const MARKER_JITTER_SIGMA_PX: f64 = 0.3;
    /// Lighting drift over a trial: the gel's brightness stays within this
    /// fraction of its value at the start.
    pub const LIGHTING_DRIFT_FRACTION: f64 = 0.05;
    /// Tactile data older than this is a stale-data fault, s.
    pub const STALE_AFTER_S: f64 = 0.100;
}

/// The Azure Kinect in NFOV mode.
pub mod kinect {
    /// Depth image width, px.
    pub const WIDTH_PX: u32 = 640;
    /// Depth image height, px.
    pub const HEIGHT_PX: u32 = 576;
    /// Footprint of one pixel on the board at the nominal mount, m.
    pub const M_PER_PX_AT_BOARD: f64 = 0.002;
    /// Depth noise, m (one sigma).
    pub const DEPTH_NOISE_SIGMA_M: f64 = 0.0015;
    /// Fraction of points that are outliers.
    pub const OUTLIER_FRACTION: f64 = 0.005;
}

/// The noise a real cell has, drawn per trial.
pub mod noise {
    /// Fixture placement vs the task, m (one sigma, in x and in y).
    pub const FIXTURE_XY_SIGMA_M: f64 = 0.0005;
    /// Fixture placement vs the task, rad (one sigma, yaw).
    pub const FIXTURE_YAW_SIGMA_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;
    /// Camera-to-robot calibration error, m (one sigma, each axis).
    pub const CAMERA_TRANSLATION_SIGMA_M: f64 = 0.0015;
    /// Camera-to-robot calibration error, rad (one sigma, each axis).
    pub const CAMERA_ROTATION_SIGMA_RAD: f64 = 0.3 * std::f64::consts::PI / 180.0;
    /// True camera mount vs the nominal one, m (one sigma, each axis).
    pub const CAMERA_MOUNT_TRANSLATION_SIGMA_M: f64 = 0.002;
    /// True camera mount vs the nominal one, rad (one sigma, each axis).
    pub const CAMERA_MOUNT_ROTATION_SIGMA_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;
    /// Bias of the arm's wrench read-back, N (one sigma, each axis, drawn per trial).
    pub const WRENCH_BIAS_FORCE_SIGMA_N: f64 = 1.0;
    /// Bias of the arm's wrench read-back, N m (one sigma, each axis).
    pub const WRENCH_BIAS_TORQUE_SIGMA_NM: f64 = 0.05;
    /// Noise of the arm's wrench read-back, N (one sigma, each axis).
    pub const WRENCH_NOISE_FORCE_SIGMA_N: f64 = 0.5;
    /// Noise of the arm's wrench read-back, N m (one sigma, each axis).
    pub const WRENCH_NOISE_TORQUE_SIGMA_NM: f64 = 0.02;
    /// Cut-off of the wrench read-back's low-pass filter, Hz.
    pub const WRENCH_LOW_PASS_HZ: f64 = 100.0;
    /// Lag of the arm behind streamed targets, s.
    pub const ARM_TRACKING_LAG_S: f64 = 0.008;
}

/// When an operation counts as done, judged from the physical state.
pub mod success {
    /// Slot: the centreline is inside the channel where |y| is at most this, m.
    pub const SLOT_MAX_ABS_Y_M: f64 = 0.0023;
    /// Slot: and z is at most this, m.
    pub const SLOT_MAX_Z_M: f64 = 0.022;
    /// Slot: over at least this much of the channel's length, m.
    pub const SLOT_MIN_INSIDE_LENGTH_M: f64 = 0.040;
    /// Insert: the shell is at least this deep in the receptacle, m.
    pub const INSERT_MIN_DEPTH_M: f64 = 0.010;
}

/// The simulated Azure Kinect's optics and artefacts beyond the spec's table
/// (choices; see `sim/README.md`, "Camera").
pub mod kinect_model {
    /// Focal length of the pinhole model, px, square pixels (choice: 0.85 m / 425 px
    /// gives the spec's 2 mm a pixel on the board at the nominal mount; the field of
    /// view is then 74 x 68 degrees, close to NFOV's 75 x 65).
    pub const FOCAL_LENGTH_PX: f64 = 425.0;
    /// Closest range the sensor returns, m (NFOV unbinned operating range).
    pub const MIN_RANGE_M: f64 = 0.50;
    /// Farthest range the sensor returns, m.
    pub const MAX_RANGE_M: f64 = 3.86;
    /// A pixel whose 4-neighbour differs in depth by more than this sits on a depth
    /// edge and may become a flying pixel, m.
    pub const FLYING_PIXEL_EDGE_M: f64 = 0.008;
    /// Chance that a pixel on a depth edge becomes a flying pixel (its depth and
    /// colour mixed between the two sides).
    pub const FLYING_PIXEL_PROBABILITY: f64 = 0.35;
    /// An outlier's range is the true range times a factor drawn uniformly from
    /// this interval.
    pub const OUTLIER_RANGE_FACTOR: (f64, f64) = (0.7, 1.3);
    /// Colour noise, sRGB levels (one sigma, each channel).
    pub const COLOUR_NOISE_SIGMA: f64 = 2.0;
}

/// Shapes of the gripper and arm as the camera sees them (choices: a WSG-50 with
/// flat fingers on a UR5e wrist; only their occlusion matters).
pub mod gripper_geometry {
    /// Finger size in the TCP frame T: along x (width), y (thickness), z (length), m.
    pub const FINGER_SIZE_M: [f64; 3] = [0.020, 0.008, 0.050];
    /// Gripper body size in T: x, y (along the closing direction), z, m.
    pub const BODY_SIZE_M: [f64; 3] = [0.050, 0.146, 0.072];
    /// Radius of the wrist cylinder above the body, m.
    pub const WRIST_RADIUS_M: f64 = 0.045;
    /// Length of the wrist cylinder along T's -z, m.
    pub const WRIST_LENGTH_M: f64 = 0.130;
    /// Radius of the capsules standing in for the forearm and upper arm, m.
    pub const LINK_RADIUS_M: f64 = 0.040;
    /// The shoulder joint in B, where the upper arm starts, m (UR5e base at R's
    /// origin, shoulder 0.163 m above it).
    pub const SHOULDER_IN_BOARD_M: [f64; 3] = [0.30, -0.15, 0.163];
    /// Height of the elbow above the midpoint of shoulder and wrist, m.
    pub const ELBOW_RISE_M: f64 = 0.25;
    /// sRGB colour of fingers and body.
    pub const GRIPPER_COLOUR: [u8; 3] = [70, 70, 75];
    /// sRGB colour of the arm's links.
    pub const ARM_COLOUR: [u8; 3] = [190, 195, 200];
}

/// The referee's tolerances and windows beyond the spec's success rules
/// (choices; see `sim/README.md`, "Referee").
pub mod referee {
    /// Follow: the grasp point may fall this short of the asked arc length, m.
    pub const FOLLOW_ARC_TOLERANCE_M: f64 = 0.005;
    /// Pivot: the cable counts as around the peg where its centreline is within
    /// this horizontal distance of the shaft axis, m (the cap's radius: the region
    /// the cap covers).
    pub const PIVOT_ZONE_RADIUS_M: f64 = 0.012;
    /// Pivot: the wrap may fall at most this short of the asked angle, rad (10
    /// degrees), for an operation and for the whole task alike.
    pub const PIVOT_ANGLE_TOLERANCE_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;
    /// Whole task: the angle asked of a pivot is the goal layout's taut wrap
    /// (the least a routed cable wraps it); the wrap needed is never less than
    /// this, rad (15 degrees), nor more than the taut wrap itself.
    pub const PIVOT_TASK_MIN_ANGLE_RAD: f64 = 15.0 * std::f64::consts::PI / 180.0;
    /// Insert: how far a shell corner may stand outside the receptacle's walls
    /// and still count as inside (the physics' contact tolerance), m.
    pub const INSERT_WALL_TOLERANCE_M: f64 = 0.0002;
    /// A fixture counts as achieved once it has held this long without a break, s
    /// (or when it holds in the last snapshot); losing it afterwards is mode C.
    pub const HOLD_CONFIRM_S: f64 = 0.5;
    /// The cable counts as caught on top of a fixture where its centreline lies
    /// over a solid part of the footprint no lower than the part's top plus the
    /// cable radius less this, m.
    pub const SNAG_HEIGHT_TOLERANCE_M: f64 = 0.001;
    /// The fingers are clear of the cable and plug when they hold neither and
    /// each finger box is at least this far from the cable's surface and from
    /// the plug's shell and overmould, m. Operations and whole tasks are judged
    /// only on such a state.
    pub const FINGER_CLEARANCE_M: f64 = 0.005;
    /// The history the simulator records for the referee: one snapshot every
    /// this much simulated time, s (20 Hz; the spec asks at least 10 Hz).
    pub const HISTORY_INTERVAL_S: f64 = 0.05;
    /// ... and at most this many snapshots; when full, the older half is
    /// thinned to every second snapshot, so recent ones stay at full rate and
    /// memory stays bounded (about 3.5 kB a snapshot).
    pub const HISTORY_CAPACITY: usize = 2048;
    /// The runner's release before judging (a choice): the fingers open this
    /// much wider than they are, m (a small opening, so they do not sweep into
    /// a fixture beside the grasp), ...
    pub const RELEASE_OPENING_M: f64 = 0.01;
    /// ... at this speed, m/s, ...
    pub const RELEASE_OPENING_SPEED_M_PER_S: f64 = 0.05;
    /// ... backs out of a rigid contact first (a finger pressed into a
    /// fixture, as a protective stop leaves it), along the horizontal force
    /// the environment exerts on the tool while it exceeds this, N, ...
    pub const RELEASE_BACKOUT_FORCE_N: f64 = 10.0;
    /// ... by at most this much, m, ...
    pub const RELEASE_BACKOUT_MAX_M: f64 = 0.01;
    /// ... at this speed, m/s, ...
    pub const RELEASE_BACKOUT_SPEED_M_PER_S: f64 = 0.01;
    /// ... then the TCP rises this far, m, ...
    pub const RELEASE_LIFT_M: f64 = 0.08;
    /// ... at this speed, m/s, ...
    pub const RELEASE_LIFT_SPEED_M_PER_S: f64 = 0.05;
    /// ... and, lifted clear of every fixture, the fingers open to this width
    /// (a cable caught between them or draped on one, drawn up with the lift,
    /// falls free), m, ...
    pub const RELEASE_WIDE_OPENING_M: f64 = 0.05;
    /// ... and the world is left to settle this long before it is judged, s.
    pub const RELEASE_SETTLE_S: f64 = 1.0;
    /// Mode D rather than B when the cable's closest approach to a fixture that
    /// never held exceeds this, m.
    pub const FAR_FROM_FIXTURE_M: f64 = 0.030;
}

/// The simulator's physical model where the spec is silent (choices; see
/// `sim/README.md`, "Model").
pub mod sim_model {
    /// Axial stiffness EA of the cable, N (choice: a USB 2.0 cable's copper
    /// conductors and jacket; 40 N stretches a metre by 2 mm).
    pub const CABLE_AXIAL_STIFFNESS_N: f64 = 2.0e4;
    /// Kinetic friction as a fraction of static friction for every pair (choice;
    /// the spec's drawn coefficient is the static one).
    pub const KINETIC_OVER_STATIC_FRICTION: f64 = 0.8;
    /// Stiffness-proportional (Rayleigh) damping of the cable's bending and
    /// twist, s (choice: the first bending mode of a 0.1 m overhang, about 8 Hz, is
    /// damped at about a quarter of critical).
    pub const CABLE_BEND_DAMPING_S: f64 = 0.01;
    /// Linear kinematic hardening of the cable's set: the hardening modulus as
    /// a fraction of the elastic stiffness (EI for bend, GJ for twist) (choice:
    /// kinematic, as annealed copper strands show a Bauschinger effect; 0.1
    /// makes a bend held at a curvature `k` above the yield `y` keep
    /// `(1 - y / k) / 1.1` of itself when let go, which puts the spec's
    /// springback check (`sim/tests/cable.rs`) inside its ranges).
    pub const CABLE_HARDENING_OVER_STIFFNESS: f64 = 0.1;
    /// Twist yields at this many times the drawn yield curvature, as a twist
    /// rate in rad/m (choice: von Mises on a homogeneous round section, where
    /// the outer fibre yields in torsion at `E / (sqrt 3 G)` times the bending
    /// yield curvature, and GJ = 0.75 EI with J = 2 I gives G = 0.375 E: 1.54).
    /// Bend and twist share one yield surface (an ellipsoid in moments).
    pub const CABLE_TWIST_YIELD_OVER_BEND: f64 = 1.54;
    /// Static friction coefficient of the cable on itself and on its plug
    /// (choice: the spec gives none; a PVC jacket on PVC or on the plug's
    /// overmould, about the low end of the cable's friction on fixtures).
    pub const CABLE_SELF_FRICTION: f64 = 0.3;
    /// Damping of the cable's and plug's absolute motion (air, internal losses), 1/s.
    pub const AIR_DAMPING_PER_S: f64 = 0.5;
    /// Radial stiffness of the cable pinched between flat fingers, N/m (choice:
    /// 40 N squeezes it by 0.2 mm).
    pub const CABLE_PINCH_STIFFNESS_N_PER_M: f64 = 2.0e5;
    /// The finger pads' compliance in series with the pinched part: the
    /// GelSight's elastomer on one finger and the other finger's elastomer pad
    /// together yield `delta = (F / k)^(1 / GEL_PAD_EXPONENT)` under a grip
    /// force `F` (choice: silicone a few millimetres thick, Shore 00, stiffens
    /// as the part sinks in, roughly as a Hertzian contact, exponent 1.5; 20 N
    /// sinks a part 1.0 mm into the pads, 1 N 0.14 mm, 0.3 N 0.06 mm, so the
    /// grip force falls off over a fraction of a millimetre as the fingers
    /// open, as the paper's "open slowly until the grip force falls below a
    /// threshold" needs). In N / m^1.5.
    pub const GEL_PAD_STIFFNESS: f64 = 20.0 / 3.1622776601683794e-5;
    /// The exponent of the pads' force-indentation law (see
    /// [`GEL_PAD_STIFFNESS`]).
    pub const GEL_PAD_EXPONENT: f64 = 1.5;
    /// How fast the pads' dent recovers when a squeezed part slips out, m/s
    /// (choice: silicone's viscoelastic recovery, a 1 mm dent in 50 ms).
    pub const GEL_PAD_RECOVERY_M_PER_S: f64 = 0.02;
    /// Bending stiffness of the joint between the cable and the plug's
    /// overmould (strain relief), N m/rad, about each axis; twist likewise.
    pub const PLUG_JOINT_STIFFNESS_NM_PER_RAD: f64 = 0.02;
    /// Thickness of the sheet-metal wall closing the shell's open (-y) half,
    /// m (choice). The spec's tongue spans the opening's whole length, so the
    /// simulated wall passes it (it does not collide with the tongue) as a real
    /// shell's wall passes beside a real, narrower tongue.
    pub const PLUG_SHELL_WALL_M: f64 = 0.0003;
    /// Hold of a USB-A receptacle's contact springs on a seated plug, N
    /// (choice, where board-spec.md is silent: a real receptacle's springs
    /// latch into the shell's windows, and USB 2.0 asks at least 10 N to pull
    /// a Standard-A plug out). It acts along the receptacle's axis on a free
    /// plug seated at least [`RECEPTACLE_LATCH_DEPTH_M`] deep, as static
    /// friction against a slip outward: a pull below it leaves the plug where
    /// it is. Going in meets no more than the walls.
    pub const RECEPTACLE_RETENTION_N: f64 = 10.0;
    /// Depth of the shell's tip below the housing's top from which the
    /// receptacle's springs hold it, m (choice: the last 2 mm of the 12 mm
    /// travel).
    pub const RECEPTACLE_LATCH_DEPTH_M: f64 = 0.010;
    /// Fraction of the plug's mass in its metal shell (the rest in the overmould).
    pub const PLUG_SHELL_MASS_FRACTION: f64 = 0.4;
    /// Stiffness of the arm's contact with rigid things (board, fixtures) through
    /// the fingers, N/m (choice: the protective stop trips at 0.5 mm).
    pub const ARM_CONTACT_STIFFNESS_N_PER_M: f64 = 1.0e5;
    /// Time constant of the arm's first-order tracking of streamed targets, s
    /// (choice: the spec's lag; a ramp target is followed this far behind).
    pub const ARM_TRACKING_TIME_CONSTANT_S: f64 = super::noise::ARM_TRACKING_LAG_S;
    /// The arm's TCP acceleration limit, m/s^2 (choice, UR5e-like: the
    /// controller reaches the 0.10 m/s speed limit in 10 ms; with the
    /// deceleration profile of `physics/arm.rs` a ramp at 0.10 m/s still lags
    /// about 8 ms).
    pub const ARM_MAX_LINEAR_ACCELERATION_M_PER_S2: f64 = 10.0;
    /// The arm's TCP angular acceleration limit, rad/s^2 (choice, as the linear
    /// one: 0.5 rad/s in 10 ms).
    pub const ARM_MAX_ANGULAR_ACCELERATION_RAD_PER_S2: f64 = 50.0;
    /// Correlation time of the drift of the wrench read-back's bias, s (choice:
    /// an Ornstein-Uhlenbeck process around zero with the spec's bias sigma as
    /// its stationary spread, started from a draw of that spread; over a 60 s
    /// trial the bias wanders by about its own sigma).
    pub const WRENCH_BIAS_CORRELATION_S: f64 = 60.0;
    /// Periods of the GelSight's lighting drift, s (choice: each light's
    /// brightness is 1 plus the spec's drift fraction times a mix of two sines
    /// with periods drawn uniformly from this range, zero at the start, so the
    /// reference frame taken at the start is valid then and off by at most the
    /// spec's fraction later).
    pub const TACTILE_LIGHTING_PERIOD_RANGE_S: (f64, f64) = (60.0, 300.0);
    /// Admittance of the arm's compliant axes in force mode, m/s per N and rad/s
    /// per N m.
    pub const ARM_FORCE_MODE_ADMITTANCE: [f64; 2] = [0.005, 0.2];
    /// Correlation time of the arm's repeatability error, s (an
    /// Ornstein-Uhlenbeck drift with the spec's sigma).
    pub const ARM_REPEATABILITY_CORRELATION_S: f64 = 1.0;
    /// Time the gripper takes to build its grip force once the fingers touch, s.
    pub const GRIPPER_FORCE_RISE_S: f64 = 0.02;
    /// Gel pad on the finger at T's +y: centre along T's z, m (the pad covers the
    /// last 15 mm of the finger, whose tip is at T's z = 0).
    pub const PAD_CENTRE_Z_IN_TCP_M: f64 = -0.0075;
    /// Radius to which a finger's four edges along T's z are rounded where the
    /// cable meets them, m (a choice: a finger with square corners catches a
    /// chain of straight segments where the cable rounds a corner, since the
    /// bend can only sit at a node; a real cable bends round the edge).
    pub const FINGER_EDGE_RADIUS_M: f64 = 0.003;
    /// Pad size along P's x (T's x) and P's y (T's z), m.
    pub const PAD_SIZE_M: [f64; 2] = [0.020, 0.015];
    /// Widest GelSight imprint of a pressed cable, in cable diameters (choice:
    /// the soft gel bulges round a deeply pressed cable, so the imprint's width
    /// keeps growing with force per length past the cable's own diameter, up to
    /// twice it; below that the spec's linear area holds).
    pub const GEL_IMPRINT_MAX_WIDTH_OVER_CABLE_DIAMETER: f64 = 2.0;
}

/// The goal layout: the cable routed through every fixture as a person would
/// leave it (choices; see `sim/README.md`, "Goal layout").
pub mod goal_layout {
    /// Bend radius of the cable where it turns freely on the board between
    /// fixtures, m.
    pub const BEND_RADIUS_M: f64 = 0.025;
    /// Bend radius of the two arcs that lift the cable from the board into the
    /// plug standing in the connector, m.
    pub const PLUG_BEND_RADIUS_M: f64 = 0.020;
    /// Angle above the board of the straight rise between those two arcs, rad (70 degrees).
    pub const PLUG_RISE_ANGLE_RAD: f64 = 70.0 * std::f64::consts::PI / 180.0;
    /// Arc length over which the cable climbs from the board onto a slot's
    /// channel floor (and back down after it), m.
    pub const SLOT_RAMP_LENGTH_M: f64 = 0.020;
    /// Straight stretches between fixtures shorter than this carry no slack, m.
    pub const MIN_SLACK_STRETCH_M: f64 = 0.040;
    /// Slack stays this far from every fixture's footprint (beyond the cable's
    /// radius) and from the board's edges, m.
    pub const SLACK_CLEARANCE_M: f64 = 0.004;
    /// Spacing of the goal centreline's points, m.
    pub const POINT_SPACING_M: f64 = 0.001;
    /// A stretch carrying slack stays straight this far from each end, m.
    pub const SLACK_LEAD_M: f64 = 0.010;
    /// Bend radius of the arcs of a slack bump, m.
    pub const SLACK_BEND_RADIUS_M: f64 = 0.020;
    /// The steepest a slack bump turns off its stretch, rad (85 degrees).
    pub const SLACK_MAX_ANGLE_RAD: f64 = 85.0 * std::f64::consts::PI / 180.0;
}
