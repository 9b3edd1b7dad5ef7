#!/usr/bin/env bash
# Regenerate the committed example reports (reports/) from a release build:
#   bash reports/regenerate.sh
# About 5 minutes on a 2-core machine (recommend is most of it). The outputs
# are deterministic: a second run changes nothing.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/gearopt
$bin recommend --ratio 2.57 --out reports/recommendation.md --quiet
$bin report designs/ev-reducer.toml --out reports/ev-reducer-review.md --quiet
$bin report designs/paper-table2.toml --out reports/paper-table2-review.md --quiet
$bin reproduce --out reports/paper --quiet
git status --short reports/
