# yaml-language-server: $schema=../../schemas/cell.schema.json
#
# The paper's bimanual cell on its hardware (docs/cells.md). The addresses are placeholders:
# put your own, then check every device answers with `bt-cell probe trees/cells/paper_real.yaml`.
#
#   bt-run trees/pin_insertion.yaml --cell trees/cells/paper_real.yaml --validate
#
# Every device is real: the arms are Denso RC8 controllers over b-CAP (slave mode), the wrist
# sensors ATI Net F/T boxes, the grippers Robotiq 2F-85 over RS-485, the tracker OptiTrack
# Motive over NatNet. Run it with the force loop under SCHED_FIFO (runtime.force_loop_priority).
name: paper bimanual cell (hardware)
devices:
  left:
    arm:
      bcap: {address: 192.168.0.1, wdt_ms: 400, ext_speed: [100, 100, 100]}
    ft:
      netft:
        address: 192.168.1.1               # the Net F/T box's factory address
        calibration: auto                  # READCALINFO, then netftapi2.xml
        stale_after_ms: 20                 # RDT at 1 kHz or more: 20 missed records
    gripper:
      robotiq:
        serial: /dev/ttyUSB0               # the USB/RS-485 adapter
        slave_id: 9
        stale_after_ms: 250
    # What hangs after the sensor, for gravity compensation and the tool point (the paper's
    # stack: Gamma, 2F-85 with its coupling; SimConfig::paper has the same figures).
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
  right:
    arm:
      bcap: {address: 192.168.0.2, wdt_ms: 400, ext_speed: [100, 100, 100]}
    ft:
      netft:
        address: 192.168.1.2
        stale_after_ms: 20
    gripper:
      robotiq:
        serial: /dev/ttyUSB1
        slave_id: 9
    tool:
      tcp_in_sensor: {xyz: [0.0, 0.0, 0.159]}
      mass: 0.9
      com: [0.0, 0.0, 0.07]
  tracker:
    natnet: {server: 192.168.0.10}         # Motive's y-up frame to the cell's z-up by default
limits:
  max_force: 30.0
  max_torque: 2.0
runtime:
  force_loop_priority: 80                  # SCHED_FIFO; needs CAP_SYS_NICE or root
