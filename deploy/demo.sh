#!/usr/bin/env bash
# The main job: installs, builds, and runs the demo end to end on this machine:
#   1. the optics core from the CLI (Mie, a medium, the validation slab);
#   2. weftd on loopback with a fresh data directory; the example thread job and the example fabric
#      job submitted through the CLI with live progress (the fabric's thread is the same spec as the
#      thread job, so weftd takes it from its cache); results downloaded; the fabric job resubmitted
#      to show the cache answering at once; the renderer example asking weftd for the fabric BSDF
#      (a cache hit) and rendering a scene with Embree; the server stopped;
#   3. pictures of the fabric BSDF, and its plots from a quick in-process preview run.
# Outputs go to runs/demo/ (printed at the end). Budgets: WEFT_DEMO_PHOTONS (thread photons, both
# jobs), WEFT_DEMO_RAYS (fabric rays per incident cell), WEFT_DEMO_PREVIEW_PHOTONS (the preview).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)"

BIN=build/release
WEFT=$BIN/client/weft
WEFTD=$BIN/server/weftd/weftd
OUT=runs/demo
PHOTONS=${WEFT_DEMO_PHOTONS:-400000}
RAYS=${WEFT_DEMO_RAYS:-2000}
PREVIEW_PHOTONS=${WEFT_DEMO_PREVIEW_PHOTONS:-20000}
rm -rf "$OUT"
mkdir -p "$OUT"

step() { printf '\n== %s\n$ %s\n' "$1" "${*:2}"; "${@:2}"; }

step "Mie theory: one particle (Bohren & Huffman's appendix sphere, absorbing)" \
  $WEFT mie --m 1.55+0.01i --x 5.2128
step "A medium: what a thread job will simulate, per band" \
  $WEFT medium examples/media/red-cotton.json --bands 450,550,650
step "The photon tracer on the validation slab (van de Hulst / MCML: Rd 0.09739, Tt 0.66096)" \
  $WEFT slab --n 1 --n-above 1 --n-below 1 --mua 10 --mus 90 --g 0.75 --thickness 0.02 --theta 0 --photons 1000000

# The service, on loopback, with a fresh data directory.
DATA=$OUT/weftd-data
PORT_FILE=$OUT/weftd.port
printf '\n== Starting weftd on loopback (data in %s)\n' "$DATA"
$WEFTD --listen 127.0.0.1:0 --data-dir "$DATA" --port-file "$PORT_FILE" >"$OUT/weftd.log" 2>&1 &
WEFTD_PID=$!
trap 'kill $WEFTD_PID 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do [ -s "$PORT_FILE" ] && break; sleep 0.1; done
[ -s "$PORT_FILE" ] || { echo "weftd did not start; see $OUT/weftd.log"; exit 1; }
export WEFT_SERVER=127.0.0.1:$(cat "$PORT_FILE")
echo "weftd listening on $WEFT_SERVER"

printf '\n== Submit the red cotton thread (33 bands) and follow its progress\n$ weft submit examples/cotton-thread.json --photons %s --follow\n' "$PHOTONS"
SUMMARY=$($WEFT submit examples/cotton-thread.json --photons "$PHOTONS" --follow --request-id demo-thread)
echo "$SUMMARY"
THREAD_JOB=${SUMMARY%% *}
step "Download the thread result" $WEFT get "$THREAD_JOB" -o "$OUT/cotton-thread.exr"
step "Download its summary" $WEFT get "$THREAD_JOB" --blob summary -o "$OUT/cotton-thread-summary.json"
step "Resubmit the same spec: the cache answers at once, no photons traced" \
  $WEFT submit examples/cotton-thread.json --photons "$PHOTONS" --wait --request-id demo-thread-again

printf '\n== Submit the red cotton plain weave (its thread = the job above: taken from the cache)\n'
printf '$ weft submit examples/fabric-red-cotton.json --photons %s --rays %s --follow\n' "$PHOTONS" "$RAYS"
SUMMARY=$($WEFT submit examples/fabric-red-cotton.json --photons "$PHOTONS" --rays "$RAYS" --follow \
  --request-id demo-fabric)
echo "$SUMMARY"
FABRIC_JOB=${SUMMARY%% *}
step "Download the fabric BSDF (reflection + transmission, fabric frame)" \
  $WEFT get "$FABRIC_JOB" -o "$OUT/fabric-red-cotton.exr"
step "Download its summary (R, T, A per incident direction and band)" \
  $WEFT get "$FABRIC_JOB" --blob summary -o "$OUT/fabric-red-cotton-summary.json"
step "Resubmit the fabric job: the cache answers at once" \
  $WEFT submit examples/fabric-red-cotton.json --photons "$PHOTONS" --rays "$RAYS" --wait --request-id demo-fabric-again
step "A renderer asks weftd for the fabric BSDF (cache hit) and renders a seat with Embree" \
  $BIN/examples/render_scene/weft_render_example --spec examples/fabric-red-cotton.json --photons "$PHOTONS" \
  --rays "$RAYS" --server "$WEFT_SERVER" --out "$OUT/render-scene"
step "Cache statistics" $WEFT cache stats
step "Jobs on the server (the fabric job's thread came from the cache: no child job)" $WEFT ls

printf '\n== Stopping weftd\n'
kill -TERM $WEFTD_PID; wait $WEFTD_PID || true
trap - EXIT

step "Pictures of the fabric from the server, lit from the front and from behind" \
  $WEFT render "$OUT/fabric-red-cotton.exr" --out "$OUT/render"
step "Plots: a quick in-process preview of the same fabric job (small budget: noisy)" \
  $WEFT run examples/fabric-red-cotton.json --photons "$PREVIEW_PHOTONS" --rays 200 --out "$OUT/fabric-preview"

printf '\nDone. Results:\n'
find "$OUT" -type f \( -name '*.exr' -o -name '*.png' -o -name '*.json' \) -not -path "*/weftd-data/*" | sort | sed 's/^/  /'
