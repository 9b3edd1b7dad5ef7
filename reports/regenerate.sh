#!/usr/bin/env bash
# Regenerate the committed example reports (reports/) from a release build:
#   bash reports/regenerate.sh
# About 20 minutes on a 2-core machine (recommend and study are most of it). The outputs
# are deterministic: a second run changes nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/gearopt
# The main job on the built-in e-axle (designs/e-axle.toml), and its review.
$bin recommend --ratio 9.03 --out reports/recommendation.md --quiet
$bin report designs/e-axle.toml --out reports/e-axle-review.md --quiet
# The ratio-2.56 spur reducer (the built-in base design up to issue 27).
$bin recommend --ratio 2.57 --design designs/spur-reducer.toml --out reports/spur-recommendation.md --quiet
$bin report designs/spur-reducer.toml --out reports/spur-reducer-review.md --quiet
$bin report designs/paper-table2.toml --out reports/paper-table2-review.md --quiet
$bin report designs/paper-chaos.toml --out reports/paper-chaos-review.md --quiet
$bin reproduce --out reports/paper --quiet
# A small ratio catalogue (5 ratios, 3 + 1 sets each: about 10 minutes).
$bin study --ratios 2.0:4.0:0.5 --design designs/spur-reducer.toml --pool 3 --references 1 --top 1 --out reports/study --quiet
git status --short reports/
