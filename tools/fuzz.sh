#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz/ (clang, ASan+UBSan, its own build dir) and runs
# each for SECONDS (default 30), then prints a report: per target the executions, seconds,
# coverage (libFuzzer's final cov:), corpus size and crashes. docs/fuzzing.md explains it.
#   tools/fuzz.sh [SECONDS] [--runs N] [--jobs N] [--report FILE] [--only a,b] [--build DIR] [--keep]
# --jobs N runs N targets at a time (default 1; CI uses one per core).
# --runs N also stops a target after N executions, whichever comes first (the release run:
# `tools/fuzz.sh 600 --runs 2000000`, i.e. 2 M executions or 10 minutes per target).
# The corpus of each target lives in BUILD/corpus/NAME (kept between runs: a second run starts
# where the first stopped; --keep is implied, delete the folder to start over); seeds are made
# at run time in BUILD/seeds/NAME from ../shared/data (or $QUAMO_DATA) when present, the golden
# MCAP logs of tests/golden and small inputs written here. Crash inputs go to BUILD/crashes/.
# Exit status: 0 when every target ran without a crash, 1 when one crashed, 2 on a setup error.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
secs=30 runs="" report="" only="" build="$here/build-fuzz" jobs=1
while [ $# -gt 0 ]; do
  case "$1" in
    --report) report=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    --runs) runs=$2; shift 2
            [[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --runs '$runs': expected a positive count" >&2; exit 2; } ;;
    --jobs) jobs=$2; shift 2
            [[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --jobs '$jobs': expected a positive count" >&2; exit 2; } ;;
    --build) build=$2; shift 2 ;;
    --keep) shift ;;
    [0-9]*) secs=$1; shift ;;
    *) echo "fuzz.sh: unknown argument '$1' (expected SECONDS, --runs N, --jobs N, --report FILE, --only a,b, --build DIR)" >&2; exit 2 ;;
  esac
done
command -v clang >/dev/null 2>&1 || { echo "fuzz.sh: clang not found (tools/deps.sh installs it)" >&2; exit 2; }
# the commit the targets are built from (the report names it, not HEAD at the end of the run)
commit=$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo '?')
git -C "$here" diff --quiet HEAD -- 2>/dev/null || commit="$commit + uncommitted changes"
cmake -S "$here" -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DQUAMO_FUZZ=ON -DQUAMO_WERROR=ON \
      -DBUILD_TESTING=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target fuzz >/dev/null

data=${QUAMO_DATA:-$here/../shared/data}
[ -d "$data" ] || data=/work/shared/data
seeds=$build/seeds
rm -rf "$seeds"
mkdir -p "$seeds" "$build/corpus" "$build/crashes" "$build/logs"
for t in "$build"/fuzz/fuzz_*; do mkdir -p "$seeds/$(basename "$t" | sed 's/^fuzz_//')"; done

# --- seeds: the shared files cut to a few frames (a 3 MB BVH makes every execution slow),
#     the golden logs, and small inputs written here ---
QUAMO_FUZZ_DATA=$data QUAMO_FUZZ_SEEDS=$seeds QUAMO_FUZZ_SRC=$here python3 - <<'PY'
import glob, json, os, re
data, seeds, src = (os.environ[k] for k in ("QUAMO_FUZZ_DATA", "QUAMO_FUZZ_SEEDS", "QUAMO_FUZZ_SRC"))
SEP = "\n--quamo-fuzz-split--\n"  # tests/fuzz/fuzz_util.h FUZZ_SEP
def put(target, name, text):
    mode = "wb" if isinstance(text, bytes) else "w"
    with open(os.path.join(seeds, target, name), mode) as f:
        f.write(text)
def read(p):
    with open(p, errors="replace") as f:
        return f.read()
def bvh_cut(text, n=6):
    head, _, motion = text.partition("MOTION")
    lines = motion.strip().splitlines()
    frames = [l for l in lines[2:] if l.strip()][:n]
    return head + "MOTION\nFrames: %d\n%s\n%s\n" % (len(frames), lines[1], "\n".join(frames))
def amc_cut(text, n=4):
    out, frames = [], 0
    for line in text.splitlines():
        if re.fullmatch(r"\s*\d+\s*", line):
            frames += 1
            if frames > n: break
        out.append(line)
    return "\n".join(out) + "\n"
# BVH
put("bvh", "tiny.bvh", """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
0 90 0 0 0 0 0 0 0
1 90 0 10 0 0 5 0 0
""")
for p in sorted(glob.glob(os.path.join(data, "mocap/cmu/bvh/*.bvh"))):
    put("bvh", os.path.basename(p), bvh_cut(read(p)))
# ASF + AMC
for asf in sorted(glob.glob(os.path.join(data, "mocap/cmu/asfamc/*.asf"))):
    stem = os.path.basename(asf)[:-4]
    for amc in sorted(glob.glob(os.path.join(os.path.dirname(asf), stem + "_*.amc")))[:2]:
        put("asfamc", os.path.basename(amc) + ".pair", read(asf) + SEP + amc_cut(read(amc)))
# DeepMimic: character + motion of a few frames
chars = os.path.join(data, "mocap/deepmimic/characters/humanoid3d.txt")
if os.path.exists(chars):
    for p in sorted(glob.glob(os.path.join(data, "mocap/deepmimic/motions/*.txt")))[:6]:
        m = json.loads(read(p))
        m["Frames"] = m["Frames"][:4]
        put("deepmimic", os.path.basename(p) + ".pair", read(chars) + SEP + json.dumps(m))
# AMP CSV: skeleton + a few rows
skel = os.path.join(data, "mocap/amp_cmu/csv/amp_humanoid_skeleton.json")
if os.path.exists(skel):
    for p in sorted(glob.glob(os.path.join(data, "mocap/amp_cmu/csv/amp_humanoid_*.csv")))[:4]:
        rows = read(p).splitlines()[:7]
        put("ampcsv", os.path.basename(p) + ".pair", read(skel) + SEP + "\n".join(rows) + "\n")
# pose CSV: identity poses, one dropped frame
cols = ["time_s", "root_x", "root_y", "root_z"] + \
       ["j%d_%s" % (j, c) for j in range(24) for c in "wxyz"]
body = lambda t: ",".join([repr(t), "0", "0.9", "0"] + ["1", "0", "0", "0"] * 24)
put("posecsv", "tiny.csv", "# seed\n" + ",".join(cols) + "\n" +
    "\n".join(body(t) for t in (0.0, 1 / 30, 3 / 30)) + "\n")
# joint map: a map for the CMU skeleton (the target's default names), and names + map pairs
put("joint_map", "cmu.map", "pelvis Hips\nleft_hip LeftUpLeg\nright_hip RightUpLeg\nspine1 Spine\n"
    "left_knee LeftLeg\nright_knee RightLeg\nspine2 Spine offset 0 1.4 0\nleft_ankle LeftFoot\n"
    "right_ankle RightFoot\nspine3 Spine1\nleft_foot LeftToeBase\nright_foot RightToeBase\n"
    "neck Neck1\nleft_collar - twist LeftShoulder rotation-only\nhead Head\n"
    "left_shoulder LeftArm\nright_shoulder RightArm\nleft_elbow LeftForeArm\n"
    "right_elbow RightForeArm\nleft_wrist LeftHand\nright_wrist RightHand\n"
    "left_hand LFingers twist LeftFingerBase # comment\n")
put("joint_map", "names.pair", "joint_Root\nHips\nUpperLeg_L\nLowerLeg_L\nFoot_L\nUpperLeg_R\n"
    "LowerLeg_R\nFoot_R\nSpine\nChest\nNeck\nHead\nmixamorig:LeftArm\nBip01 L Forearm\n"
    "lHand\nrshoulder\nrelbow\nwrist.R" + SEP + "pelvis Hips\nhead \"Head\" offset 0 1 0\n")
# URDF: the shared robot models and small trees (a chain with every joint type, a branch)
for p in sorted(glob.glob(os.path.join(data, "robots/*/*.urdf"))):
    put("urdf", os.path.basename(p), read(p))
put("urdf", "chain.urdf", """<?xml version="1.0"?>
<robot name="chain">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tip"/>
  <joint name="j1" type="revolute"><origin xyz="0 0 0.1" rpy="0.1 -0.2 0.3"/>
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="10"/></joint>
  <joint name="j2" type="continuous"><origin xyz="0.3 0 0"/><parent link="l1"/>
    <child link="l2"/><axis xyz="0 1 1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.2" velocity="0.5" effort="100"/></joint>
  <joint name="jt" type="fixed"><origin xyz="0.1 0 0"/><parent link="l3"/><child link="tip"/>
  </joint>
</robot>
""")
put("urdf", "branch.urdf", "<robot name='b'><link name='p'/><link name='a'/><link name='c'/>"
    "<joint name='ja' type='revolute'><parent link='p'/><child link='a'/>"
    "<limit lower='-1' upper='1' velocity='1' effort='1'/></joint>"
    "<joint name='jc' type='fixed'><parent link='p'/><child link='c'/></joint></robot>\n")
# mapping files: the repo's G1 and H1 maps with their URDFs, and the toy map of
# tests/robot_toy.h alone (the target checks YAML without a URDF part against that toy robot)
for name, urdf in (("g1", "unitree_g1/g1_29dof_rev_1_0.urdf"), ("h1", "unitree_h1/h1.urdf")):
    u, y = os.path.join(data, "robots", urdf), os.path.join(src, "data/robots", name + ".yaml")
    if os.path.exists(u) and os.path.exists(y):
        put("robot_map", name + ".pair", read(u) + SEP + read(y))
toy = read(os.path.join(src, "tests/robot_toy.h")).split("toy_map[] =", 1)[1].split(";", 1)[0]
put("robot_map", "toy.yaml", "".join(bytes(m, "ascii").decode("unicode_escape")
                                     for m in re.findall(r'"((?:[^"\\]|\\.)*)"', toy)))
# images: the shared JPEGs whole; Y4M: the shared clip's header and first two frames
for p in sorted(glob.glob(os.path.join(data, "media/images/*.jpg"))):
    with open(p, "rb") as f:
        put("image", os.path.basename(p), f.read())
y4m = os.path.join(data, "media/video/pose_1_288x288_60f.y4m")
if os.path.exists(y4m):
    with open(y4m, "rb") as f:
        head = f.readline()
        fields = dict((t[:1], t[1:]) for t in head.split()[1:])
        frame = int(fields[b"W"]) * int(fields[b"H"]) * 3 // 2 + len(b"FRAME\n")
        put("y4m", "pose_1_2f.y4m", head + f.read(2 * frame))
# key files (docs/security.md): a keypair, an allow-list, a servers file
K1, K2 = "hpn1(Gsag=OwKl6E(McoLG+dZ?K{&Ijv}V&oLK[/", "J4KaAy<(vDT<PL+y48%q3nV-L2ZAOU49X#cimbn}"
put("keyfile", "node.key", "# quamo node keypair\npublic %s\nsecret %s\n" % (K1, K2))
put("keyfile", "clients", "host-b %s\n\n  # a comment\nhost-c\t%s\r\n" % (K1, K2))
put("keyfile", "servers", "tcp://10.0.0.2:5555 %s\n* %s" % (K1, K2))
# launch files: the shipped ones
for p in sorted(glob.glob(os.path.join(src, "launch/*.yaml"))):
    put("launch", os.path.basename(p), read(p))
# MCAP: the golden logs
for p in sorted(glob.glob(os.path.join(src, "tests/golden/*.mcap"))):
    with open(p, "rb") as f:
        put("mcap", os.path.basename(p), f.read())
PY
# the two binary formats' seeds come from the library itself (the targets' seed writers)
QUAMO_FUZZ_SEED_OUT=$seeds/weights "$build/fuzz/fuzz_weights" -runs=0 "$seeds/weights" >/dev/null 2>&1
QUAMO_FUZZ_SEED_OUT=$seeds/checkpoint "$build/fuzz/fuzz_checkpoint" -runs=0 "$seeds/checkpoint" >/dev/null 2>&1
QUAMO_FUZZ_SEED_OUT=$seeds/msg "$build/fuzz/fuzz_msg" -runs=0 "$seeds/msg" >/dev/null 2>&1
QUAMO_FUZZ_SEED_OUT=$seeds/tflite "$build/fuzz/fuzz_tflite" -runs=0 "$seeds/tflite" >/dev/null 2>&1
# the BlazePose models, when they can be fetched (cut to max_len by libFuzzer: still seeds)
if models=$(bash "$here/tools/fetch_models.sh" --quiet 2>/dev/null | tail -1); then
  cp "$models"/*.tflite "$seeds/tflite/"
fi

QUAMO_FUZZ_SEED_OUT=$seeds/y4m "$build/fuzz/fuzz_y4m" -runs=0 "$seeds/y4m" >/dev/null 2>&1
QUAMO_FUZZ_SEED_OUT=$seeds/image "$build/fuzz/fuzz_image" -runs=0 "$seeds/image" >/dev/null 2>&1
QUAMO_FUZZ_SEED_OUT=$seeds/regressor "$build/fuzz/fuzz_regressor" -runs=0 "$seeds/regressor" >/dev/null 2>&1


# the Foxglove client ops quamo-bridge parses (docs/bridge.md): each op it knows, one it does not,
# one nested to the limit (jansson is not instrumented: the seeds lead into our checks)
if [ -d "$seeds/foxglove_op" ]; then
  printf '%s' '{"op":"subscribe","subscriptions":[{"id":1,"channelId":3},{"id":2,"channelId":4}]}' > "$seeds/foxglove_op/subscribe"
  printf '%s' '{"op":"unsubscribe","subscriptionIds":[1,2,4294967295]}' > "$seeds/foxglove_op/unsubscribe"
  printf '%s' '{ "op" : "getParameters", "parameterNames": ["a\u00e9", null, true, -1.5e3], "id": "x" }' > "$seeds/foxglove_op/other"
  printf '%s' '{"op":"subscribe","subscriptions":[{"id":1,"channelId":2,"x":[[[[[[[[[[[[{}]]]]]]]]]]]]}]}' > "$seeds/foxglove_op/deep"
fi

# the request paths quamo-bridge's HTTP side checks: the page, a vendor file, a traversal
if [ -d "$seeds/http_path" ]; then
  printf '%s' '/' > "$seeds/http_path/root"
  printf '%s' '/vendor/three.module.js' > "$seeds/http_path/vendor"
  printf '%s' '/sub/../../outside/secret' > "$seeds/http_path/traversal"
  printf '%s' '/link' > "$seeds/http_path/link"
fi

# --- runs --- (the targets write each input to a file: in memory when /dev/shm is there)
if [ -z "${TMPDIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ]; then export TMPDIR=/dev/shm; fi
max_len() { case "$1" in msg) echo 4096 ;; mcap) echo 131072 ;; tflite) echo 4194304 ;; image|y4m) echo 262144 ;; *) echo 65536 ;; esac; }
# one target: its log, then its report row in logs/NAME.row (exit 1 when it crashed)
run_one() {
  local t=$1 name corpus art log before start rc took execs cov ft found what
  name=$(basename "$t" | sed 's/^fuzz_//')
  corpus=$build/corpus/$name art=$build/crashes/$name log=$build/logs/$name.log
  mkdir -p "$corpus" "$art"
  before=$(ls "$art" | wc -l)
  start=$(date +%s)
  set +e
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  "$t" -max_total_time="$secs" ${runs:+-runs="$runs"} -max_len="$(max_len "$name")" -timeout=25 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="$art/" "$corpus" "$seeds/$name" >"$log" 2>&1
  rc=$?
  set -e
  took=$(( $(date +%s) - start ))
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | sed 's/cov: //')
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | sed 's/ft: //')
  found=$(( $(ls "$art" | wc -l) - before ))
  what=""
  if [ "$rc" -ne 0 ]; then
    [ "$found" -gt 0 ] || found=1
    what=$(grep -m1 -oE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer): [a-z-]+( [a-z-]+)?|runtime error: .*' "$log" | head -1)
    what="$what ($(ls -t "$art" | head -1))"
  fi
  echo "| $name | ${execs:-?} | $took | ${cov:-?} | ${ft:-?} | $(ls "$corpus" | wc -l) | $found | $what |" >"$build/logs/$name.row"
  echo "fuzz: $name: ${execs:-?} executions in ${took} s, cov ${cov:-?}, crashes $found $what" >&2
  [ "$rc" -eq 0 ]
}
# --jobs N targets at once (each libFuzzer process is single-threaded)
names=() running=0 crashed=0
for t in "$build"/fuzz/fuzz_*; do
  name=$(basename "$t" | sed 's/^fuzz_//')
  if [ -n "$only" ] && ! [[ ",$only," == *",$name,"* ]]; then continue; fi
  names+=("$name")
  rm -f "$build/logs/$name.row"
  if [ "$running" -ge "$jobs" ]; then wait -n || crashed=1; running=$((running - 1)); fi
  run_one "$t" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do wait -n || crashed=1; running=$((running - 1)); done
rows=()
for name in "${names[@]}"; do
  if [ -f "$build/logs/$name.row" ]; then rows+=("$(cat "$build/logs/$name.row")"); else rows+=("| $name | ? | ? | ? | ? | ? | 1 | no result |"); crashed=1; fi
done
out=$(
  echo "| target | executions | seconds | cov | ft | corpus | crashes | first crash (input in crashes/) |"
  echo "|---|---:|---:|---:|---:|---:|---:|---|"
  printf '%s\n' "${rows[@]}"
)
echo "$out"
if [ -n "$report" ]; then
  {
    echo "# Fuzz report"
    echo
    echo "$(date -u +'%Y-%m-%d %H:%M UTC'), targets built from commit $commit,"
    echo "machine: $(uname -sm), $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo 2>/dev/null | head -1),"
    echo "\`tools/fuzz.sh $secs${runs:+ --runs $runs} --jobs $jobs\` on $(nproc) cores, clang $(clang -dumpversion), ASan+UBSan; cov = libFuzzer's"
    echo "final \`cov:\` (edges reached), ft = features, corpus = inputs kept."
    echo
    echo "$out"
  } >"$report"
  echo "fuzz: report written to $report" >&2
fi
exit "$crashed"
