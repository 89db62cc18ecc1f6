#!/usr/bin/env bash
# End-to-end check of `weft slab`: the documented example prints the JSON keys, the numbers add up
# to 1, and bad input exits 2 with one line naming the flag. Usage: cli_slab_test.sh PATH_TO_WEFT
set -u
weft="$1"
fail() { echo "FAIL: $*"; exit 1; }

out=$("$weft" slab --n 1.4 --n-above 1 --n-below 1 --mua 0.5 --mus 0.5 --g 0.9 --thickness 1 \
      --theta 0 --photons 20000 --json) || fail "example run exited $?"
for key in r_specular r_diffuse t_unscattered t_diffuse absorbed r_diffuse_stderr t_diffuse_stderr \
           photons events_per_second step_cap_hits; do
  [[ "$out" == *"\"$key\":"* ]] || fail "missing key $key in: $out"
done
[[ "$out" == *'"photons":20000'* ]] || fail "photon count: $out"
# R + T + A (+ roulette bookkeeping) = 1 to the printed precision.
sum=$(python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(d['r_specular']+d['r_diffuse']+d['t_unscattered']+d['t_diffuse']+d['absorbed']+d['discarded']-d['roulette_net'])" "$out") \
  || fail "not JSON: $out"
python3 -c "import sys; sys.exit(0 if abs(float(sys.argv[1]) - 1) < 1e-6 else 1)" "$sum" || fail "sum $sum"

"$weft" slab --mua 1 --mus 1 --thickness inf --incidence diffuse --photons 1000 --mode analog \
  --threads 2 > /dev/null || fail "semi-infinite diffuse analog run"
"$weft" slab --mua 1 --mus 1 --photons 1000 | grep -q "r_diffuse" || fail "table output"

check_bad() {
  local expect="$1"; shift
  local err rc
  err=$("$weft" slab "$@" 2>&1 >/dev/null); rc=$?
  [[ $rc -eq 2 ]] || fail "'$*' exited $rc, want 2"
  [[ $(printf '%s\n' "$err" | wc -l) -eq 1 ]] || fail "'$*' printed more than one line: $err"
  [[ "$err" == "weft slab: --$expect"* ]] || fail "'$*' said: $err"
}
check_bad g --g 1 --mus 1
check_bad mua --mua -0.5
check_bad thickness --thickness 0
check_bad theta --theta 95
check_bad photons --photons 0
check_bad mode --mode fast
check_bad incidence --incidence sideways
check_bad threads --threads 0
check_bad n-above --n-above 0
echo PASS
