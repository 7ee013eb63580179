#!/usr/bin/env bash
# Rebuilds the seed corpora tests/fuzz/corpus/<target>/ from the project's real files
# (configs, the URDFs, the launch files, the EMG recordings) and the seeds
# make_fuzz_seeds generates (Myo sessions, paths, topic samples, CSVs in the project's
# formats). A target whose input starts with a selector byte gets its seeds behind the
# byte of their kind. Every seed is small (the corpora stay well under 2 MB in all).
#
# usage: tests/fuzz/make_corpus.sh BUILD_FUZZ_DIR     (make_fuzz_seeds must be built)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:?usage: make_corpus.sh BUILD_FUZZ_DIR}
corpus=$root/tests/fuzz/corpus
emg_data=/work/shared/data/libemg-myo

rm -rf "$corpus"
mkdir -p "$corpus"/{config,csv,urdf,launch_file}
"$build/bin/make_fuzz_seeds" "$corpus" "$root"

# with_byte BYTE SRC DEST [LINES]: DEST = the byte, then SRC (its first LINES lines).
with_byte() {
  local byte=$1 src=$2 dest=$3 lines=${4:-}
  {
    printf "\\x$(printf %02x "$byte")"
    if [ -n "$lines" ]; then head -n "$lines" "$src"; else cat "$src"; fi
  } > "$dest"
}

# fuzz_config: 0 fixture-controller, 1 robot-driver, 2 sim-operator, 3 intent-estimator,
# 4 load_pipeline_params (the service file, and its bare "intent" section).
with_byte 0 "$root/configs/fixture-controller.json" "$corpus/config/fixture-controller.json"
with_byte 1 "$root/configs/robot-driver.json" "$corpus/config/robot-driver.json"
with_byte 1 "$root/configs/sim/robot-driver.json" "$corpus/config/robot-driver-sim.json"
with_byte 2 "$root/configs/sim-operator.json" "$corpus/config/sim-operator.json"
with_byte 3 "$root/configs/intent-estimator.json" "$corpus/config/intent-estimator.json"
with_byte 4 "$root/configs/intent-estimator.json" "$corpus/config/pipeline-service-file.json"
python3 - "$root/configs/intent-estimator.json" "$corpus/config/pipeline-section.json" <<'EOF'
import json, sys
section = json.load(open(sys.argv[1]))["intent"]
open(sys.argv[2], "wb").write(b"\x04" + json.dumps(section, indent=1).encode())
EOF

# fuzz_csv: 0 any table, 1 a replay trajectory, 2 a demonstration, 3 an EMG recording.
with_byte 0 "$root/tests/emg/data/libemg_myo_segments.csv" "$corpus/csv/table_segments.csv" 40
{
  printf '\x01'
  echo "t,x,y,z,vx,vy,vz,fx,fy,fz,gamma"
  for k in 0 1 2 3 4 5 6 7; do
    echo "0.00$k,0.5,0.00$k,0.05,0,0.01,0,0.1,0,-0.2,0.$k"
  done
} > "$corpus/csv/replay_trajectory.csv"
with_byte 3 "$root/tests/emg/data/libemg_emg_data_myo.csv" "$corpus/csv/emg_libemg.csv" 120
with_byte 3 "$root/tests/emg/data/libemg_myo_segments.csv" "$corpus/csv/emg_segments.csv" 120
if [ -d "$emg_data/myo_dataset" ]; then
  with_byte 3 "$emg_data/myo_dataset/R_0_C_2_EMG.csv" "$corpus/csv/emg_myo_rest.csv" 150
  with_byte 3 "$emg_data/myo_dataset/R_0_C_0_EMG.csv" "$corpus/csv/emg_myo_class0.csv" 150
fi

cp "$root/configs/robot/miro_like.urdf" "$root/tests/robot/data/rrp_test.urdf" "$corpus/urdf/"
cp "$root"/configs/launch/*.json "$corpus/launch_file/"

du -sh "$corpus"
for d in "$corpus"/*/; do echo "$(basename "$d"): $(ls "$d" | wc -l) seeds, $(du -sk "$d" | cut -f1) KB"; done
