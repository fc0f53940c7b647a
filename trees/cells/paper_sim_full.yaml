# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The paper's simulated cell with every `sim:` field written out, each at the paper's value
# (driver-sim's SimConfig::paper; a test checks that this file equals it). Copy it as a map of
# what can be changed: any field left out of a `sim:` section keeps the value below, at every
# level, so a real cell file names only what it changes (`sim: {tolerances: {holes: {along:
# 0.0005}}}`). Lists (the holes, the tool segments) are replaced whole. Units: m, kg, s, rad, N.
# Where each figure comes from: docs/simulation.md.
#
#   bt-run trees/pin_insertion.yaml --cell trees/cells/paper_sim_full.yaml
name: paper bimanual cell (simulated, every scene field written out)
devices:
  left: {arm: sim, gripper: sim, ft: sim}
  right: {arm: sim, gripper: sim, ft: sim}
  tracker: sim
limits:
  max_force: 30.0
  max_torque: 2.0
sim:
  control_period: 0.001          # s: the control and sensor period; physics substeps divide it
  left:
    base: {xyz: [0.0, 0.521, 0.0], rpy: [0.0, 0.0, 0.0]}    # world: half of the 1.042 m between the bases (paper)
    home_tool: {xyz: [0.35, 0.0, 0.3], rpy: [3.141592653589793, 0.0, 0.0]}  # base frame, tool pointing down
    servo_lag: 0.015             # s: first-order lag after the velocity/acceleration-limited step
    lab_wrist_limits: false      # true: the lab's J5 ±95°, J6 ±185° instead of the URDF's
  right:
    base: {xyz: [0.0, -0.521, 0.0], rpy: [0.0, 0.0, 0.0]}
    home_tool: {xyz: [0.35, 0.0, 0.3], rpy: [3.141592653589793, 0.0, 0.0]}
    servo_lag: 0.015
    lab_wrist_limits: false
  workspace:                     # world box the tool point must stay in (the floor 2 cm under the table top)
    min: [-0.3, -1.0, -0.02]
    max: [1.0, 1.0, 1.2]
  tool:                          # flange -> tool point (the closed fingertips' centre)
    segments:
      - {name: ft_sensor_and_couplers, origin: {xyz: [0.0, 0.0, 0.039], rpy: [0.0, 0.0, 0.0]}}
      - {name: gripper_tool_point, origin: {xyz: [0.0, 0.0, 0.144], rpy: [0.0, 0.0, 0.0]}}
  compliance:                    # the sensor and fingers as one spring from the nominal tool pose
    lateral_stiffness: 20000.0   # N/m across the tool axis
    axial_stiffness: 30000.0     # N/m along it
    damping_ratio: 0.7
    mass: 0.4                    # kg: finger pads and the held object
    max_deflection: 0.01         # m: beyond it the arm stops with a collision fault
  contact:                       # penalty contact per sphere probe
    stiffness: 400000.0          # N/m per probe, every pair unless materials or pairs say otherwise
    damping_ratio: 0.3
    friction: 0.3                # held object on wood or the table, unless pairs says otherwise
    pad_friction: 0.5            # finger pads on the environment
    materials:                   # surface stiffness, N/m per probe; a pair's is its two in series, ka kb / (ka + kb)
      table: {stiffness: null}   # null: 2 x contact.stiffness, so two such surfaces give contact.stiffness exactly
      stick: {stiffness: null}   # pine
      pin: {stiffness: null}     # steel
      pad: {stiffness: null}     # finger pads
    pairs:                       # each pair that can touch; a figure here overrides the materials and the single figures above
      pad_table: {stiffness: null, friction: null}   # friction null: pad_friction
      pad_stick: {stiffness: null, friction: null}
      pad_pin: {stiffness: null, friction: null}     # the pads on the free pin
      pin_table: {stiffness: null, friction: null}   # friction null: friction
      pin_stick: {stiffness: null, friction: null}   # the held pin on the stick's top and in its holes
      stick_table: {stiffness: null, friction: null} # the held stick's corners on the table
    regularization_velocity: 1.0e-5  # m/s: the Coulomb friction's smoothing
    omega_h: 0.5                 # substeps keep omega * h at most this
    max_substeps: 64             # per control period
  gripper:                       # Robotiq 2F-85
    pad_width: 0.022             # m across the closing direction
    pad_length: 0.035            # m along the approach axis
    tip_probe_radius: 0.0015     # m
    grasp_friction: 0.4          # pad-object: grip capacity = 2 * this * force
    min_grasp_depth: 0.002       # m: less pad overlap along the approach axis and it squeezes out
    min_grasp_overlap: 0.003     # m: ... or across the pad width
    slip_stiffness: 20000.0      # N/m: in-hand slip per period = excess load / this
    pivot_stiffness: 200.0       # N m/rad: an object pivots about the closing axis when the contact torque passes the pads' friction; it turns by the excess / this per period
    initial_width: 0.085         # m: open at the start
    advance_peak: 0.0002         # m: the fingertips' four-bar overshoot ...
    advance_peak_width: 0.025    # m: ... at this width
  ft:                            # ATI Gamma SI-32-2.5 (range and resolution are the device's)
    sensor_offset: 0.024         # m along the flange z
    end_effector_mass: 0.9       # kg hanging on the sensor
    end_effector_com: [0.0, 0.0, 0.07]   # m, sensor frame
    end_effector_inertia: [2.08e-3, 1.89e-3, 1.03e-3, 0.0, 0.0, 0.0]   # kg m² about the com, sensor axes: Ixx, Iyy, Izz, Ixy, Ixz, Iyz
    noise_force: [0.01, 0.01, 0.02]      # N, Gaussian sigma per sample
    noise_torque: [0.0003, 0.0003, 0.0002]  # N m
    offset_force_max: 0.5        # N: raw offset drawn once per trial in ±this
    offset_torque_max: 0.02      # N m
  tracker:                       # OptiTrack
    rate_hz: 50.0                # sample and hold
    position_error_max: 0.003    # m per axis, drawn once per trial per body (paper: 0.5-3 mm)
    orientation_error_max: 0.05  # rad about a random axis (paper: 0.01-0.05 rad)
    position_jitter: 0.0001      # m, Gaussian sigma per sample
    orientation_jitter: 0.0005   # rad
  table:
    top_z: 0.0
    extent: [-0.3, 1.2, -1.2, 1.2]   # m: xmin, xmax, ymin, ymax
  pin:                           # paper, Table I: r = 4 mm, l = 30 mm
    radius: 0.004
    length: 0.03
    edge_radius: 0.0004          # m: the round at both ends
    mass: 0.0118                 # kg (steel)
    # Frame at one end face, z along the axis: lying on the table along world x, its centre
    # at (0.40, 0.521, 0.004) in front of the left arm.
    pose: {xyz: [0.385, 0.521, 0.004], rpy: [0.0, 1.5707963267948966, 0.0]}
  stick:                         # paper: 20 x 50 x 270 mm of wood
    size: [0.27, 0.05, 0.02]     # m: x, y, z
    mass: 0.16                   # kg (pine)
    pose: {xyz: [0.4, -0.521, 0.01], rpy: [0.0, 0.0, 0.0]}   # frame at its centre, in front of the right arm
    holes:                       # blind, in the top face, on the middle axis
      - {x: -0.05, y: 0.0}
      - {x: 0.0, y: 0.0}
      - {x: 0.05, y: 0.0}
    hole_diameter: 0.0081        # m (paper, Table I: 8.1 mm)
    hole_depth: 0.015            # m
    hole_edge_radius: 0.0002     # m: the broken mouth edge
  # ± bounds of the true scene's deviations, drawn once per seed. 0 here: the perfect scene,
  # the same in every trial. trees/cells/paper_varied.yaml sets the paper cell's estimates
  # (in the comments).
  tolerances:
    holes:
      along: 0.0                 # m, each hole along the stick (paper_varied: 0.0005)
      across: 0.0                # m, each hole across it (0.0005)
      diameter: 0.0              # m, all holes (0.00005)
    pin:
      radius: 0.0                # m (0.000025: ±0.05 mm on the diameter)
      length: 0.0                # m (0.00005)
      placement_position: 0.0    # m in world x and y (0.003)
      placement_yaw: 0.0         # rad on the table (0.02)
      grasp_yaw: 0.0             # rad in the hand about the approach axis (0.05)
      grasp_tilt: 0.0            # rad in the hand about the closing axis (0.05)
    stick:
      size: 0.0                  # m on each size (0.00005)
      placement_position: 0.0    # m (0.003)
      placement_yaw: 0.0         # rad (0.02)
      grasp_yaw: 0.0             # rad (0.05)
      grasp_pitch: 0.0           # rad about the closing axis (0.05)
