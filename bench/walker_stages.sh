#!/usr/bin/env bash
# The walker's update stage by stage, in x86-64 instructions per update (callgrind, release
# build): each walker benchmark of capstep_bench runs under callgrind, collecting only inside
# Walker<S>::update, and each stage's inclusive instruction count is divided by the number of
# updates. Stages: CoM estimate (estimate_com: FK + CoM of the measured joints, IMU), stepping
# (the walker's pendulum, capture_step::Controller::update, stride feedbacks), motion
# (generate_motion), leg IK (LegSolver::solve), mass model (what Walker::solve_legs does besides
# the IK: since issue 14's third pass the mass model's CoM comes from the CoM estimate's FK pass,
# so nearly 0), feed-forward (Walker::add_feedforward: FK of the new targets, link moments,
# gravity_feedforward), the rest (command filter, state machine, bookkeeping).
# Only the timed loop's updates count: collection is on inside the benchmark function and off
# again inside `warmed_up`, which builds the walker and walks it 2 s (callgrind toggles at each
# matching entry and exit).
#   bash bench/walker_stages.sh [benchmark-regex]   (default: every BM_walker_update*)
set -euo pipefail
cd "$(dirname "$0")/.."
source tests/deps.sh
# shellcheck disable=SC2086
capstep_install_deps $CAPSTEP_DEPS_CORE $CAPSTEP_DEPS_TEST
bench=build/release/bench/capstep_bench
cmake --preset release >/dev/null
cmake --build --preset release --target capstep_bench >/dev/null
filter=${1:-BM_walker_update}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '| benchmark | updates | total | CoM estimate | stepping | motion | leg IK | mass model | feed-forward | rest |\n'
printf '| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n'
for name in $("$bench" --benchmark_list_tests --benchmark_filter="$filter"); do
  scalar=${name#*<}
  scalar=${scalar%>}
  valgrind --tool=callgrind --callgrind-out-file="$out/cg" \
    --toggle-collect="*BM_walker_update*" --toggle-collect="*warmed_up<$scalar>*" \
    "$bench" --benchmark_filter="^${name}\$" --benchmark_min_time=0.1 >/dev/null 2>&1
  callgrind_annotate --inclusive=yes "$out/cg" >"$out/annotated" 2>/dev/null
  # Calls of each function from the raw profile (names are compressed to "(id)" after first use).
  awk -v S="$scalar" -v NAME="$name" -v ANN="$out/annotated" '
    function key(name) {
      if (index(name, "Walker<" S ">::update(")) return "update";
      if (index(name, "Walker<" S ">::measure(")) return "measure";
      if (index(name, "Walker<" S ">::stepping_input(")) return "stepping";
      if (index(name, "generate_motion<" S ">(")) return "motion";
      if (index(name, "LegSolver<" S ">::solve(")) return "legs";
      if (index(name, "Walker<" S ">::solve_legs(")) return "solve_legs";
      if (index(name, "Walker<" S ">::add_feedforward(")) return "feedforward";
      return "";
    }
    /^c?fn=\(/ {
      id = $1; sub(/^c?fn=/, "", id); sub(/\).*/, ")", id)
      rest = $0; sub(/^c?fn=\([0-9]+\) ?/, "", rest)
      if (rest != "") names[id] = rest
      if ($0 ~ /^cfn=/) current = id
      next
    }
    /^calls=/ { split($0, a, /[= ]/); calls[key(names[current])] += a[2] }
    END {
      while ((getline line < ANN) > 0) {
        if (line !~ /^ *[0-9,]+ \(/) continue
        n = line; sub(/^ */, "", n); sub(/ .*/, "", n); gsub(/,/, "", n)
        fn = line; sub(/^[^:]*:/, "", fn)
        k = key(fn)
        if (k != "" && !(k in incl)) incl[k] = n
      }
      u = calls["update"]
      if (u == 0) { print "| " NAME " | no updates collected |"; exit 1 }
      # solve_legs inlined into update (GCC may): the legs alone.
      solve_legs = ("solve_legs" in incl) ? incl["solve_legs"] : incl["legs"]
      mass = solve_legs - incl["legs"]
      rest = incl["update"] - incl["measure"] - incl["stepping"] - incl["motion"] - solve_legs - incl["feedforward"]
      printf "| %s | %d | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f |\n", NAME, u, incl["update"] / u,
             incl["measure"] / u, incl["stepping"] / u, incl["motion"] / u, incl["legs"] / u, mass / u,
             incl["feedforward"] / u, rest / u
    }' "$out/cg"
done
