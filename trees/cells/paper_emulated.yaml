# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The paper's bimanual cell, emulated: every device is a real driver (b-CAP, RDT, Modbus RTU
# over TCP, NatNet) pointed at 127.0.0.1, where `bt-cell emulate` serves the simulated cell
# behind the real protocols:
#
#   bt-cell emulate trees/cells/paper_emulated.yaml --sim &
#   bt-run trees/pin_insertion.yaml --cell trees/cells/paper_emulated.yaml
#
# (`bt-cell emulate trees/cells/paper_sim.yaml` serves the same ports.) The ports are fixed and
# distinct, below the Linux ephemeral range; engine/emulated-cell's `ServePlan::paper_emulated`
# holds the same numbers and a test checks that the two agree. Loopback only: never put another
# address here. The run is on the wall clock, with the simulator's physics, noise and contacts.
name: paper bimanual cell (emulated on loopback)
devices:
  left:
    arm: {bcap: {address: 127.0.0.1, port: 28007}}
    ft: {netft: {address: 127.0.0.1, rdt_port: 28152, calinfo_port: 28151, http_port: 28180}}
    gripper: {robotiq: {tcp: "127.0.0.1:28502"}}
    # The simulated tool stack (SimConfig::paper): the tool point 159 mm along the sensor's z,
    # 0.9 kg with its centre of mass 70 mm along z.
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
    # The simulator's box (SimConfig::paper: x -0.3..1.0, y -1..1, z -0.02..1.2 in the world),
    # in this arm's base frame (base at y = +0.521). The floor is 2 cm under the table top,
    # as in the simulated cell: a compliant hold on the table commands the tool point just
    # below the surface (the VS060 default box stops at z = 0, the table itself).
    workspace: {min: [-0.3, -1.521, -0.02], max: [1.0, 0.479, 1.2]}
  right:
    arm: {bcap: {address: 127.0.0.1, port: 28017}}
    ft: {netft: {address: 127.0.0.1, rdt_port: 28252, calinfo_port: 28251, http_port: 28280}}
    gripper: {robotiq: {tcp: "127.0.0.1:28503"}}
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
    workspace: {min: [-0.3, -0.479, -0.02], max: [1.0, 1.521, 1.2]}
  tracker: {natnet: {server: 127.0.0.1, command_port: 28510, data_port: 28511}}
limits:
  max_force: 30.0
  max_torque: 2.0
