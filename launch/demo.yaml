# The live demo (README's main command, `bash tools/demo.sh`): the embedded walking motion with
# estimator-like noise -> the QuaMo filter -> the G1 retargeter; quamo-compare prints the
# running MPJPE and Accel of the raw and the filtered stream against the truth, quamo-record
# writes everything to ${RUN}/demo.mcap, quamo-bridge serves it live (Foxglove WebSocket on
# ws://localhost:8765, the live page on http://localhost:8765/). The player plays `seconds`
# and is required, so the stack stops when it is done. Without the shared data (no robot
# models under ${DATA}) the retargeter is left out with one line. Format: docs/launch.md.
#   quamo-launch launch/demo.yaml [--set seconds=20] [--set noise=trace] [--set robot=h1]
vars:
  seconds: "8"     # how long the player plays
  noise: hmr2      # hmr2, trace or none
  rate: "60"       # frames per second
  tracks: "1"      # people in the stream
  robot: g1        # g1, h1 (under the shared data folder) or a URDF
  port: "8765"     # the bridge's WebSocket and web page
grace: 3
nodes:
  # consumers first, so that nothing the player sends is lost; the player last
  - name: filter
    exec: quamo-filter
    endpoints: {sub: ">ipc://${RUN}/raw", pub: "@ipc://${RUN}/filtered"}
    args: [--period, "0.5"]
    ready: status
    respawn: {delay: 0.1, max: 5, window: 60}
  - name: retarget
    exec: quamo-retarget
    endpoints: {sub: ">ipc://${RUN}/filtered", pub: "@ipc://${RUN}/robot"}
    args: [--robot, "${robot}", --period, "0.5"]
    ready: status
    respawn: {delay: 0.5, max: 3, window: 30}
    when_exists: "${DATA}/robots"   # g1's and h1's models (shared data): without them, left out
  - name: recorder
    exec: quamo-record
    args: [-o, "${RUN}/demo.mcap", --sub, ">ipc://${RUN}/raw", --sub, ">ipc://${RUN}/filtered",
           --sub, ">ipc://${RUN}/robot"]
  - name: compare
    exec: quamo-compare
    endpoints: {sub: ">ipc://${RUN}/raw,>ipc://${RUN}/filtered"}
    args: [--check-offline, --period, "2"]
  - name: bridge
    exec: quamo-bridge
    endpoints: {sub: ">ipc://${RUN}/raw,>ipc://${RUN}/filtered,>ipc://${RUN}/robot"}
    args: [--port, "${port}"]
    respawn: true
  - name: player
    exec: quamo-play-mocap
    endpoints: {pub: "@ipc://${RUN}/raw"}
    args: [--rate, "${rate}", --noise, "${noise}", --tracks, "${tracks}", --duration, "${seconds}",
           --start-delay, "1"]
    required: true
