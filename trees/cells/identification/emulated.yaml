# yaml-language-server: $schema=../../../schemas/cell.schema.json
#
# Identifying the paper's gripper stack over the real protocols, on the wall clock: the real
# drivers of trees/cells/paper_emulated.yaml (b-CAP, RDT, Modbus, NatNet on 127.0.0.1 at its
# ports), against the simulated identification cell served behind them:
#
#   bt-cell emulate trees/cells/identification/gripper.yaml &
#   bt-cell identify plan trees/cells/identification/emulated.yaml --arm left --max-tool-speed 0.25 -o traj.json
#   bt-cell identify run trees/cells/identification/emulated.yaml --arm left traj.json
#
# Two changes from paper_emulated.yaml: the workspace boxes are opened to the arm's reach (as
# the simulated identification cells': an excitation trajectory swings the whole arm, and
# `identify run` checks every point of it against the box before moving), and the RC8's slave
# call timeout and staleness bounds are raised above the stalls of a shared 2-core machine
# (tests/emulated_cell.rs does the same), which would end a 10 s stream in a healthy run. The
# RC8 declares 0.25 m/s at the tool point: plan with --max-tool-speed 0.25.
# docs/force-control.md, "Identification on the wall clock".
name: identification over the real protocols (emulated on loopback)
devices:
  left:
    arm: {bcap: {address: 127.0.0.1, port: 28007, slave_call_timeout_ms: 100, stale_after_ms: 200}}
    ft: {netft: {address: 127.0.0.1, rdt_port: 28152, calinfo_port: 28151, http_port: 28180, stale_after_ms: 100}}
    gripper: {robotiq: {tcp: "127.0.0.1:28502"}}
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
    workspace: {min: [-1.5, -1.5, -0.02], max: [1.5, 1.5, 1.5]}
  right:
    arm: {bcap: {address: 127.0.0.1, port: 28017, slave_call_timeout_ms: 100, stale_after_ms: 200}}
    ft: {netft: {address: 127.0.0.1, rdt_port: 28252, calinfo_port: 28251, http_port: 28280, stale_after_ms: 100}}
    gripper: {robotiq: {tcp: "127.0.0.1:28503"}}
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
    workspace: {min: [-1.5, -1.5, -0.02], max: [1.5, 1.5, 1.5]}
  tracker: {natnet: {server: 127.0.0.1, command_port: 28510, data_port: 28511}}
limits:
  max_force: 30.0
  max_torque: 2.0
