#!/usr/bin/env bash
# Fresh-machine demo: installs the dependencies, builds, then runs the main job on the
# built-in example: the 23-run design and the ANOVA of the paper's 10 % moisture data.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
mkdir -p out
echo "== the quadratic orthogonal rotatable design (3 factors, Table 3 levels) =="
build/bin/pelletcal doe --factors 3 --names X1,X2,X3 \
  --units "1e9 N/m^3,kPa,-" --centre 1.0,40,1.1 --step 0.4,10,0.05 -o out/design.csv
cat out/design.csv
echo
echo "== ANOVA of hardness, paper Table 4 (axial level coded 1.682) =="
build/bin/pelletcal anova experiments/paper/table4_doe_10pct.csv --factors X1,X2,X3 \
  --response hardness_N --recode-axial 2=1.682 --html out/anova_hardness.html
echo
echo "== Target search: settings matching the measured 10 % pellet (14.02 N, 13.41 mJ) =="
build/bin/pelletcal optimize experiments/paper/table4_doe_10pct.csv --factors X1,X2,X3 \
  --target hardness_N=14.02 --target chewiness_mJ=13.41
echo
echo "HTML report: out/anova_hardness.html"
