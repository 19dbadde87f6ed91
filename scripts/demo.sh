#!/usr/bin/env bash
# Fresh-machine demo: installs the dependencies, builds, then runs the main job on the
# built-in example -- a coarse calibration of the bond parameters at 10 % moisture against the
# measured axial pellet (one round: 23-run design + 10-20 verification pellets, a few minutes on 2 cores) --
# and the ANOVA report of the paper's own 10 % design.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
mkdir -p out
echo "== calibration at 10 % moisture (built-in coarse example) =="
# out/ is the demo's scratch space: --force lets it replace an archive an older pelletcal wrote
# there (files without the 0.2 checksum stamp are refused otherwise); its own archive resumes.
status=0
build/bin/pelletcal calibrate --config experiments/demo/campaign.toml \
  --measurements experiments/paper/table1_tpa_measured.csv --moisture 10 --jobs "$(nproc)" \
  --archive out/demo_campaign.h5 --html out/demo_calibration.html --force || status=$?
echo
echo "== ANOVA of the paper's Table 4 (hardness, axial level coded 1.682) =="
build/bin/pelletcal anova experiments/paper/table4_doe_10pct.csv --factors X1,X2,X3 \
  --response hardness_N --recode-axial 2=1.682 --html out/anova_hardness.html
echo
echo "Reports: out/demo_calibration.html, out/anova_hardness.html; campaign archive: out/demo_campaign.h5"
# Exit 4 means the calibration ran but its verification missed the tolerance: the demo has
# done its job and says so; any other failure is passed on.
if [ "$status" -eq 4 ]; then
  echo "Note: the coarse demo pellet was not verified within 5 % (its status above says why)."
  exit 0
fi
exit "$status"
