#!/bin/bash
# OpenFOAM's scalarTransportFoam against masslab on cases/gaussian_3d (masslab issue 10, item 8).
#
# Optional for users, never run by CI. Needs Debian's openfoam package (apt-get install -y openfoam, OpenFOAM
# v1912: scalarTransportFoam, blockMesh in /usr/bin, environment in /usr/share/openfoam/etc/bashrc) and a built
# ./build/masslab.
#
# The case (cases/gaussian_3d.toml): rho0 = exp(-|x - (0.5,0.5,0.5)|^2 / (2 0.1^2)) in the unit periodic cube,
# u = (1, 1, 1), t_end = 1 (the blob comes back to its start). For each N and div scheme, one script run:
#   blockMesh: one hex block of N^3 cells, the three pairs of faces cyclic (periodic);
#   0/T: the exact cell averages at t = 0 (closed form, gaussian_3d_field.py); 0/U uniform (1 1 1); DT = 0;
#   scalarTransportFoam: ddt scheme $DDT (default CrankNicolson 0.9), div(phi,T) Gauss <scheme> (default: QUICK,
#   vanLeer, linearUpwind, LUST, limitedLinear 1; Gauss linear is unbounded and 2.5x worse than QUICK at 32^3),
#   deltaT = CO dx / 3 (OpenFOAM's Courant number 0.5 sum|phi| dt / V = 3 dt / dx = CO, default 0.5),
#   PBiCGStab + DILU to 1e-10 absolute, writes ASCII at t = 1;
#   rel L1 = sum |T - exact| / sum |exact| over the cells against the exact cell averages at t = 1.
# Wall seconds: the whole OpenFOAM run (blockMesh + writing 0/T + scalarTransportFoam) and the solver alone.
# Then masslab's whole run (`/usr/bin/time ./build/masslab run cases/gaussian_3d.toml --set fv.cells=[M,M,M]`,
# weno5z + ssprk3, CFL 0.4, its defaults) at the smallest M in $ML_LEVELS whose rel L1 is <= OpenFOAM's best at
# each N, and the ratio of the whole-run times.
#
# Usage: tools/peers/openfoam_gaussian_3d.sh [N ...]           (default: 32 64)
# Environment: SCHEMES (';'-separated div schemes), DDT, CO, ML_LEVELS, MASSLAB (binary), WORK (scratch folder),
#              OMP_NUM_THREADS (masslab threads; OpenFOAM runs serial).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(32 64)
SCHEMES=${SCHEMES:-"QUICK;vanLeer;linearUpwind grad(T);LUST grad(T);limitedLinear 1"}
DDT=${DDT:-CrankNicolson 0.9}
CO=${CO:-0.5}
ML_LEVELS=${ML_LEVELS:-"12 16 20 24 28 32 40 48 64 80 96"}
MASSLAB=${MASSLAB:-$repo/build/masslab}
WORK=${WORK:-$(mktemp -d /tmp/openfoam_gaussian_3d.XXXXXX)}
field="/usr/bin/python3 $here/gaussian_3d_field.py"

# The binaries need $WM_PROJECT_DIR/etc (their controlDict): source OpenFOAM's environment unless it is set.
if [ -z "${WM_PROJECT_DIR:-}" ]; then
  for rc in /usr/share/openfoam/etc/bashrc /usr/lib/openfoam/*/etc/bashrc /opt/openfoam*/etc/bashrc; do
    # shellcheck disable=SC1090
    if [ -f "$rc" ]; then set +eu; . "$rc" 2>/dev/null; set -eu; break; fi
  done
fi
command -v scalarTransportFoam >/dev/null || { echo "scalarTransportFoam not found: apt-get install -y openfoam" >&2; exit 2; }
[ -x "$MASSLAB" ] || { echo "MASSLAB=$MASSLAB is not an executable (build masslab first)" >&2; exit 2; }

now() { date +%s.%N; }

write_case() {  # dir N scheme
  local d=$1 n=$2 scheme=$3
  local dt
  dt=$(/usr/bin/python3 -c "print(repr($CO / (3 * $n)))")
  mkdir -p "$d/system" "$d/constant" "$d/0"
  local header='FoamFile { version 2.0; format ascii; class dictionary;'
  cat > "$d/system/blockMeshDict" <<EOD
$header object blockMeshDict; }
convertToMeters 1;
vertices ((0 0 0) (1 0 0) (1 1 0) (0 1 0) (0 0 1) (1 0 1) (1 1 1) (0 1 1));
blocks (hex (0 1 2 3 4 5 6 7) ($n $n $n) simpleGrading (1 1 1));
edges ();
boundary
(
  xmin { type cyclic; neighbourPatch xmax; faces ((0 4 7 3)); }
  xmax { type cyclic; neighbourPatch xmin; faces ((1 2 6 5)); }
  ymin { type cyclic; neighbourPatch ymax; faces ((0 1 5 4)); }
  ymax { type cyclic; neighbourPatch ymin; faces ((3 7 6 2)); }
  zmin { type cyclic; neighbourPatch zmax; faces ((0 3 2 1)); }
  zmax { type cyclic; neighbourPatch zmin; faces ((4 5 6 7)); }
);
mergePatchPairs ();
EOD
  cat > "$d/system/controlDict" <<EOD
$header object controlDict; }
application scalarTransportFoam;
startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT $dt;
writeControl runTime; writeInterval 1; purgeWrite 0;
writeFormat ascii; writePrecision 17; writeCompression off; timeFormat general; timePrecision 6;
runTimeModifiable false;
EOD
  cat > "$d/system/fvSchemes" <<EOD
$header object fvSchemes; }
ddtSchemes { default $DDT; }
gradSchemes { default Gauss linear; }
divSchemes { default none; div(phi,T) Gauss $scheme; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
EOD
  cat > "$d/system/fvSolution" <<EOD
$header object fvSolution; }
solvers { T { solver PBiCGStab; preconditioner DILU; tolerance 1e-10; relTol 0; } }
SIMPLE { nNonOrthogonalCorrectors 0; }
EOD
  cat > "$d/constant/transportProperties" <<EOD
$header object transportProperties; }
DT DT [0 2 -1 0 0 0 0] 0;
EOD
  local cyclic='boundaryField { ".*" { type cyclic; } }'
  cat > "$d/0/U" <<EOD
FoamFile { version 2.0; format ascii; class volVectorField; object U; }
dimensions [0 1 -1 0 0 0 0];
internalField uniform (1 1 1);
$cyclic
EOD
}

write_t0() {  # dir N
  local d=$1 n=$2
  {
    echo 'FoamFile { version 2.0; format ascii; class volScalarField; object T; }'
    echo 'dimensions [0 0 0 0 0 0 0];'
    $field init "$n" -
    echo 'boundaryField { ".*" { type cyclic; } }'
  } > "$d/0/T"
}

echo "machine: $(nproc) CPUs; $(uptime | sed 's/.*load/load/'); OpenFOAM $(dpkg-query -W -f '${Version}' openfoam 2>/dev/null || echo '(version unknown)')"
echo "ddt $DDT, Courant $CO (dt = CO dx / 3), work folder $WORK"
printf '%-4s %-22s %-12s %-9s %-9s %-9s %s\n' N scheme "rel L1" "whole s" "solver s" steps "min/max"
declare -A best_err best_scheme best_wall
for n in "${sizes[@]}"; do
  IFS=';' read -r -a schemes <<< "$SCHEMES"
  for scheme in "${schemes[@]}"; do
    d="$WORK/n$n-$(echo "$scheme" | tr -c 'A-Za-z0-9' '_')"
    rm -rf "$d"
    write_case "$d" "$n" "$scheme"
    t0=$(now)
    blockMesh -case "$d" > "$d/log.blockMesh" 2>&1 || { echo "blockMesh failed: $d/log.blockMesh" >&2; exit 1; }
    write_t0 "$d" "$n"
    t1=$(now)
    if ! scalarTransportFoam -case "$d" > "$d/log.scalarTransportFoam" 2>&1; then
      echo "scalarTransportFoam failed ($scheme, N $n): $d/log.scalarTransportFoam" >&2; continue
    fi
    t2=$(now)
    last=$(ls -d "$d"/[0-9]* | grep -v '/0$' | sort -g -t/ -k"$(echo "$d/x" | tr -cd / | wc -c)" | tail -1)
    read -r err lo hi <<< "$($field error "$n" "$last/T" 1.0)"
    steps=$(grep -c '^Time = ' "$d/log.scalarTransportFoam" || true)
    whole=$(/usr/bin/python3 -c "print(f'{$t2 - $t0:.2f}')")
    solver=$(/usr/bin/python3 -c "print(f'{$t2 - $t1:.2f}')")
    printf '%-4s %-22s %-12s %-9s %-9s %-9s %s\n' "$n" "$scheme" "$err" "$whole" "$solver" "$steps" "$lo/$hi"
    if [ -z "${best_err[$n]:-}" ] || /usr/bin/python3 -c "import sys; sys.exit(0 if $err < ${best_err[$n]} else 1)"; then
      best_err[$n]=$err; best_scheme[$n]=$scheme; best_wall[$n]=$whole
    fi
  done
done

echo
echo "masslab: $MASSLAB run cases/gaussian_3d.toml --set fv.cells=[M,M,M] (whole run, /usr/bin/time)"
declare -A ml_err ml_wall
masslab_at() {  # M: fills ml_err[M], ml_wall[M]
  local m=$1 out="$WORK/masslab_$1"
  rm -rf "$out"
  /usr/bin/time -f '%e' -o "$out.time" "$MASSLAB" run "$repo/cases/gaussian_3d.toml" --set "fv.cells=[$m,$m,$m]" \
    --out "$out" > "$out.log" 2>&1 || true
  local t
  t=$(tail -1 "$out.time")
  ml_wall[$m]=$t
  [ -f "$out/summary.json" ] || { echo "masslab failed at M $m: $out.log" >&2; exit 1; }
  ml_err[$m]=$(/usr/bin/python3 -c "import json; print(json.load(open('$out/summary.json'))['solvers']['fv']['rel_L1'])")
  printf '  M %-4s rel L1 %-12.4e whole %s s\n' "$m" "${ml_err[$m]}" "$t"
}
printf '%-4s %-22s %-12s %-9s | %-5s %-12s %-9s %s\n' N "best scheme" "rel L1" "whole s" M "rel L1" "whole s" ratio
summary=()
for n in "${sizes[@]}"; do
  [ -n "${best_err[$n]:-}" ] || continue
  found=""
  for m in $ML_LEVELS; do
    [ -n "${ml_err[$m]:-}" ] || masslab_at "$m" >&2
    if /usr/bin/python3 -c "import sys; sys.exit(0 if ${ml_err[$m]} <= ${best_err[$n]} else 1)"; then found=$m; break; fi
  done
  if [ -z "$found" ]; then
    summary+=("$(printf '%-4s %-22s %-12s %-9s | none of ML_LEVELS reaches it' "$n" "${best_scheme[$n]}" "${best_err[$n]}" "${best_wall[$n]}")")
    continue
  fi
  ratio=$(/usr/bin/python3 -c "print(f'{${best_wall[$n]} / max(${ml_wall[$found]}, 0.01):.1f}x')")
  summary+=("$(printf '%-4s %-22s %-12s %-9s | %-5s %-12.4e %-9s %s' "$n" "${best_scheme[$n]}" "${best_err[$n]}" \
    "${best_wall[$n]}" "$found" "${ml_err[$found]}" "${ml_wall[$found]}" "$ratio")")
done
printf '%s\n' "${summary[@]}"
echo "load after: $(uptime | sed 's/.*load/load/')"
