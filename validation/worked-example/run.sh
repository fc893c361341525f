#!/usr/bin/env bash
# The worked example, end to end, on a specimen whose truth is known:
#   1. the bonded particle model run of CN5-1 plays the real beam;
#   2. speckle images rendered from it are the experiment (the seed's camera: 1600 × 1200 px,
#      30 µm/px, 1 % noise), with two images of the unloaded specimen for the noise floor;
#   3. `fpz dic` measures them;
#   4. FE is calibrated to the peak alone (the seed's practice) and to the measured fields and
#      the peak together;
#   5. the calibrated FE beam is run, and the three systems are compared.
# Usage: validation/worked-example/run.sh [OUT]   (default validation/worked-example/out)
# About 10 min on 2 idle cores (the BPM run 4–5 min of it); rerunning keeps the BPM run
# (resumed if it was interrupted) and redoes the rest.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
OUT=${1:-$HERE/out}
mkdir -p "$OUT/img" "$OUT/dic"
cargo build --release -q --manifest-path "$ROOT/Cargo.toml"
FPZ=$ROOT/target/release/fpz
cd "$OUT"

# 0. The calibration checked on a specimen it can describe: an FE beam with known f_t = 2.3 MPa,
#    G_F = 60 N/m (uniform 1 µm CMOD steps, fields at every step), imaged and measured as
#    below, then calibrated from the scene's f_t, G_F to its fields, and to its fields and peak.
mkdir -p fe_truth
sed -e 's|^law = .*|law = { type = "linear", ft = "2.3 MPa", gf = "60 N/m" }|' \
  -e 's/^max_step = 0.002/max_step = 0.001/' "$ROOT/scenes/cn5-1.toml" > fe_truth/scene.toml
printf '\n[output]\nvtk_every = 1\n' >> fe_truth/scene.toml
"$FPZ" solve fe_truth/scene.toml -o fe_truth/run > /dev/null
"$FPZ" profile fe_truth/run --from 0.9pre --to peak -o fe_truth/profiles > fe_truth/profiles.json
"$FPZ" dic synth --from-run fe_truth/run --step 0.9pre,peak --centre-mm 0,18 --mm-per-px 0.03 \
  --width 1600 --height 1200 --noise 0.01 --seed 3 \
  --ref fe_truth/ref.png --cur fe_truth/pre.png,fe_truth/peak.png
for s in pre peak; do
  "$FPZ" dic fe_truth/ref.png "fe_truth/$s.png" --subset 31 --step 31 --mm-per-px 0.03 \
    --origin-mm -23.985,35.985 -o "fe_truth/$s.csv"
done
eval "$(cd fe_truth && python3 "$HERE/numbers.py" prepare run profiles.json)"
"$FPZ" calibrate "$ROOT/scenes/cn5-1.toml" --measured DIC=fe_truth/pre.csv,fe_truth/peak.csv \
  --from "${FROM}pre" --to peak --noise dic -o fe_truth/cal_fields > /dev/null
"$FPZ" calibrate "$ROOT/scenes/cn5-1.toml" --measured DIC=fe_truth/pre.csv,fe_truth/peak.csv \
  --from "${FROM}pre" --to peak --noise dic --target-peak "$PEAK" --load-noise 8 \
  -o fe_truth/cal_fields_peak > /dev/null

# 1. The specimen: the scaled CN5-1 BPM, fields every 5 rows (states near 0.9 of the peak).
sed -e 's/^vtk_every = 25 .*/vtk_every = 5/' "$ROOT/scenes/cn5-1-bpm.toml" > specimen.toml
grep -q '^vtk_every = 5$' specimen.toml
if [[ ! -f bpm/summary.json ]]; then
  if [[ -f bpm/checkpoint.bin ]]; then
    "$FPZ" solve specimen.toml -o bpm --resume
  else
    "$FPZ" solve specimen.toml -o bpm
  fi
fi
# The two states the camera records, as the BPM picks them on its curve.
"$FPZ" profile bpm --from 0.9pre --to peak -o bpm_profiles > bpm_profiles.json

# 2. The experiment: the images at 0.9 of the peak (before it) and at the peak, one speckle
#    pattern; the camera centred 18 mm above the bottom face on the centre line.
CAMERA=(--mm-per-px 0.03 --width 1600 --height 1200 --noise 0.01)
"$FPZ" dic synth --from-run bpm --step 0.9pre,peak --centre-mm 0,18 "${CAMERA[@]}" --seed 1 \
  --ref img/ref.png --cur img/pre.png,img/peak.png
"$FPZ" dic synth "${CAMERA[@]}" --seed 2 --ref img/still0.png --cur img/still1.png

# 3. DIC: 31 px subsets on a 31 px grid, so neighbouring points share no pixel (the
#    calibration's standard errors assume independent noise). Pixel (0, 0)'s centre is at
#    x = −799.5 × 0.03, y = 18 + 599.5 × 0.03 mm.
DIC=(--subset 31 --step 31 --mm-per-px 0.03 --origin-mm -23.985,35.985)
"$FPZ" dic img/ref.png img/pre.png "${DIC[@]}" -o dic/pre.csv
"$FPZ" dic img/ref.png img/peak.png "${DIC[@]}" -o dic/peak.csv
"$FPZ" dic img/still0.png img/still1.png "${DIC[@]}" -o dic/still.csv

# 4. The first state's load fraction and the peak, then the calibrations: the residuals are
#    weighed by fpz dic's predicted noise of each point (its std column; the still pair checks
#    the prediction).
eval "$(python3 "$HERE/numbers.py" prepare)"
"$FPZ" calibrate "$ROOT/scenes/cn5-1.toml" --target-peak "$PEAK" -o cal_peak > /dev/null
"$FPZ" calibrate "$ROOT/scenes/cn5-1.toml" --measured DIC=dic/pre.csv,dic/peak.csv \
  --from "${FROM}pre" --to peak --noise dic --target-peak "$PEAK" --free e \
  -o cal_fields > /dev/null

# 5. The FE beams with the fitted laws, and the comparison of the three systems.
for c in peak fields; do
  python3 "$HERE/numbers.py" scene "$ROOT/scenes/cn5-1.toml" "cal_$c/calibration.json" > "fe_$c.toml"
  "$FPZ" solve "fe_$c.toml" -o "fe_$c" > /dev/null
done
# The jump bands hold 3 DIC points a side (grid 0.93 mm), so each side's line fit has a
# residual to estimate its error from.
"$FPZ" compare fe_fields --measured DIC=dic/pre.csv,dic/peak.csv --measured BPM=bpm \
  --from 0.9pre --to peak --rigid --jump-band 3 -o compare > /dev/null
for c in peak fields; do
  "$FPZ" systems --fe "fe_$c" --bpm bpm --dic DIC=dic/pre.csv,dic/peak.csv --jump-band 3 \
    --rigid -o "systems_$c" > /dev/null
done
python3 "$HERE/numbers.py" summary > worked_example.json
python3 "$HERE/numbers.py" figures systems_peak/report.html figures
cat worked_example.json
