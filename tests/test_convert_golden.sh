#!/usr/bin/env bash
# Every shared clip's quamo-convert output, byte for byte, against checksums recorded from
# main's build before joint matching replaced the fixed name tables (docs/mocap.md); also
# through the map --print-map writes, read back with --joint-map (BVH, ASF/AMC).
set -euo pipefail
bin="$QUAMO_BIN/quamo-convert"
data="${QUAMO_DATA:-$QUAMO_SOURCE_DIR/../shared/data}"
if [ ! -d "$data/mocap/cmu/bvh" ]; then echo "SKIP: no shared data"; exit 77; fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
bad=0 n=0
while read -r sum clip; do
  f="$data/mocap/$clip"
  [ -f "$f" ] || { echo "missing $clip"; bad=1; continue; }
  "$bin" "$f" "$tmp/o.csv" 2>"$tmp/err" || { echo "FAIL $clip: $(cat "$tmp/err")"; bad=1; continue; }
  got=$(sha256sum "$tmp/o.csv" | cut -d' ' -f1)
  [ "$got" = "$sum" ] || { echo "CHANGED $clip"; bad=1; }
  if [[ "$clip" == *.bvh || "$clip" == *.amc ]]; then
    "$bin" "$f" --print-map > "$tmp/map.txt"
    "$bin" "$f" "$tmp/m.csv" --joint-map "$tmp/map.txt" 2>/dev/null
    cmp -s "$tmp/o.csv" "$tmp/m.csv" || { echo "MAP ROUND TRIP CHANGED $clip"; bad=1; }
  fi
  n=$((n + 1))
done <<'SUMS'
cfa981ea60befcaff51d73884b241104c966a8eaa7c85a4b8ecd464c8ec7a02f amp_cmu/csv/amp_humanoid_backflip.csv
5a5d6036ffedd832d21938336de4d4f34f6b331cc0b6dca604e846c3f8cb78ba amp_cmu/csv/amp_humanoid_cartwheel.csv
3a6f8c12be7c79f33dde738d985665aa6e2897e2c0e0f72676600011f1469a06 amp_cmu/csv/amp_humanoid_dance.csv
0697fedc921a9286c172aebf48352f153f083a2a399fa815211d18e490859de5 amp_cmu/csv/amp_humanoid_hop.csv
982d273ec03cfb3841ffd0fd05325300d8dd372279647ac7b1181a4e3ed93e7b amp_cmu/csv/amp_humanoid_run.csv
e889c61f85eba5b86eb82b779feb2f56e1a9676fa23250b84319bb84721e5450 amp_cmu/csv/amp_humanoid_walk.csv
091181b00e5a1b99a5548f5660bd9a68ceb516972a203bf2ae7d4af0711734b3 cmu/asfamc/01_01.amc
d80edfccbcb8fceee5b3f0d20c03cf6c294018bcc0a9fb003c1162dd21ca96ac cmu/asfamc/02_01.amc
0d3f5c244c008963330ea3f84241ef8b30bd72b1839bbe04f70d85ed0818753f cmu/asfamc/02_02.amc
d9eb62a5162d81fb345915e69735816490833a9de02bdb5a638563b35c307283 cmu/asfamc/02_03.amc
effb937f122892a4330dc86ba677b259df0c94f0500978567680e7f8b996c93b cmu/asfamc/02_04.amc
2536c94dcdd2dc76847f73da02511eafe006260e45975f28e124a2269ed29200 cmu/asfamc/02_05.amc
345ede74b3a0b3ac5f2231f932f9bc9d5f2d44773469f45f4c5774c9ae09f2e0 cmu/asfamc/02_06.amc
05fafb88504919fc2ae31e5b1cadfb45b1c0b6ecc5cbea6fdc70e6fe2d540a34 cmu/asfamc/02_07.amc
1f1a5425cf80fb76940b7c5f44c1ded90fb4e24edad61c4301cacf026e35fd84 cmu/asfamc/02_08.amc
4a9d3f20c788489406c5ba7f14d098f729907210340bdad3ce54ed6556dda793 cmu/asfamc/11_01.amc
345f9a2498f9f8e7f078bd207bdfd2682dae705ee38fa3031305fd02c0292ab5 cmu/bvh/01_01_fairmotion.bvh
6cef000f04d20a3112671b82e05f6b705697a0d17bdf3103403c19da42e74a7c cmu/bvh/131_01_scaled_m.bvh
72ce81b4478a589fd76c93b3c69b9bc287ca1d4e836e44295974fe761405c71f cmu/bvh/131_03_scaled_m.bvh
b346e141c877b51a8a9a53c9cd38d3486422c9e74096fc96472c12ae6f886035 cmu/bvh/60_01_salsa_scaled.bvh
2ec6c670dc3a8772f7342c4de9b67013484fc086b7b9e710db3fbeb10502cf5f cmu/bvh/61_01_salsa_scaled.bvh
fdba3b0128739bb0ccc9d3eadb9392507847350be398474660ce9f3754753d5b deepmimic/motions/humanoid3d_backflip.txt
37150d876598ec5aef415259a4e10c113b3e6225b335b7c98655002945e0df42 deepmimic/motions/humanoid3d_cartwheel.txt
bc6f9de412ced265ca2dff8f385aa01543f075d880d13f1c966b87e834b198fe deepmimic/motions/humanoid3d_crawl.txt
1011fb99da3d67d45e7461746ad41a70ef9e3fd5b2a1587ca7eb6c24d20217f0 deepmimic/motions/humanoid3d_dance_a.txt
da88cc917ac4c622c50d2cdc85891c80c76ce687371a4e6e3cd5fe5465552c94 deepmimic/motions/humanoid3d_dance_b.txt
e01952c3eaea8621d021eea752c67ed873d7311e53ccbdaaaadfe427c5211440 deepmimic/motions/humanoid3d_dance_spin.txt
ea8bc5d6e17f8385b1df6ee0356e3921a14ac0df3f2edb087816d713ea9bb1ce deepmimic/motions/humanoid3d_getup_facedown.txt
a7b86e20befe82da7076650be3d420fc6572760156c9387dbec0fc5347c6fbc6 deepmimic/motions/humanoid3d_getup_faceup.txt
2748b697de653e9dfe1bf4c06cca7eea3d96e5b8ed349865d4a343864e680002 deepmimic/motions/humanoid3d_jog.txt
eeffdc265ed3ea68320127987931665d3be42c711592c225b78625719ceeb19c deepmimic/motions/humanoid3d_jump.txt
337e07ca321777e8e5823fbc07096e10e2309644bfdf7573490c3728de1deec2 deepmimic/motions/humanoid3d_kick.txt
c8310187c88b910ebaa2049c1e572ec9b4ed043c26100958cb124874d34302fd deepmimic/motions/humanoid3d_punch.txt
b432f7b32768b5a889f1b486b2897bad84259e7152690863446e0c669cda5a5e deepmimic/motions/humanoid3d_roll.txt
9ab12816d18c29ecfb3ff4ef903532296fb4c3de096b41fbf85d664c626f19e3 deepmimic/motions/humanoid3d_run.txt
3fdb6204efe887400512005c7ec2ccf6f909ca372a7cceea3b067f35028e2561 deepmimic/motions/humanoid3d_sideflip.txt
77f9f7ce90aae30b9149c1497d44e8a525db532c5574f372c4fd787bbe18aace deepmimic/motions/humanoid3d_spin.txt
4d54ca5b2af7fb97c32203e7c0567601fa73650837568f6bad8d56f068be346a deepmimic/motions/humanoid3d_spinkick.txt
e9da968cf72c90a2a9ca8c96215eabbda1723e67c2d3e69fa005e1336d0b5f9f deepmimic/motions/humanoid3d_stealthy_walk.txt
e84f94cff8c9fc097dc3b6cd9039776f92e93ef72ce80a3761aeed063cfb907a deepmimic/motions/humanoid3d_walk.txt
8a6aeaa7edf3ca7bbe189b25a15f48221f8d1b6676a34dec09308efa97bbe3c9 deepmimic/motions/humanoid3d_zombie_walk.txt
SUMS
echo "$n clips checked"
[ "$bad" -eq 0 ] && echo ok
exit "$bad"
