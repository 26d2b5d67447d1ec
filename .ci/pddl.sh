#!/usr/bin/env bash
# The PDDL export, checked by a planner that is not ours: pyperplan (PyPI, pure Python, in a
# venv) solves the exported Experiment 2 problem, and its plan, run in `dps simulate`, drops
# the cube into the hole. About a minute, most of it installing pyperplan.
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet --disable-pip-version-check pyperplan==2.1
cargo build --quiet
dps=target/debug/dps
scenario=scenarios/experiment-2-sim.dps
"$dps" run "$scenario" --seed 1 -q --memory-out "$work/exp2.json" >/dev/null
"$dps" graph "$scenario" --memory-in "$work/exp2.json" --format pddl --goal "gone(cube)" \
  --domain "$work/domain.pddl" --problem "$work/problem.pddl"
"$work/venv/bin/pyperplan" "$work/domain.pddl" "$work/problem.pddl" >"$work/pyperplan.log" 2>&1 ||
  { cat "$work/pyperplan.log"; exit 1; }
soln="$work/problem.pddl.soln"
[ -s "$soln" ] || { echo "pyperplan found no plan"; cat "$work/pyperplan.log"; exit 1; }
# `(reach-1-3--s27-0)` is `reach 1 3`: the part before `--`, with `-` read as a space.
args=()
while read -r line; do
  [ -n "$line" ] || continue
  a=${line#(}
  a=${a%)}
  a=${a%%--*}
  args+=(--do "${a//-/ }")
done <"$soln"
echo "pyperplan's plan: ${args[*]}"
"$dps" simulate "$scenario" "${args[@]}" >"$work/simulate.txt"
# After the last action the world has no cube.
last=$(awk '/^after /{block=""} {block=block $0 "\n"} END{printf "%s", block}' "$work/simulate.txt")
if grep -q "^object cube" <<<"$last"; then
  echo "the plan did not reach gone(cube):"
  cat "$work/simulate.txt"
  exit 1
fi
echo "the plan reaches gone(cube) in dps simulate"
