# Shared by the experiment scripts (sourced): profiles, data, training, evaluation and the table.
# An experiment script calls exp_init, then exp_data / exp_train / exp_row, then exp_table.
# Everything is kept under WORKDIR and reused when it exists, so a full profile interrupted at any
# point goes on where it stopped when run again (training resumes from its last checkpoint).

exp_init() {  # NAME PROFILE WORKDIR
  exp_name="$1"
  profile="$2"
  here="$(cd "$(dirname "${BASH_SOURCE[1]}")/.." && pwd)"
  bin="${SEMFUSE_BIN:-$here/build/apps/semfuse/semfuse}"
  work="${3:-$here/out/experiments/$exp_name-$profile}"
  case "$profile" in
    quick)  # a minute or two: tiny rooms and a few training steps; checks the pipeline and the table
      scenes_train=2; scenes_val=1; scenes_test=1; frames=24; size=(--width 128 --height 96)
      train_common=(--iterations 3 --batch 2 --crop 16 --lr 1e-3 --validate-every 0 --checkpoint-every 2)
      base_epochs=2; finetune_epochs=1 ;;
    full)  # hours: the campaign's data and schedule (models/README.md, scripts/train_models.sh);
      # with WORKDIR the campaign's, its models are reused under the same names
      scenes_train=100; scenes_val=6; scenes_test=10; frames=100; size=()
      train_common=(--iterations 20 --batch 4 --accumulate 2 --crop 24 --crops-per-scene 1 --lr 1e-3
                    --warmup-steps 100 --schedule cosine --min-lr 1e-5 --ema 0.998 --validate-every 5
                    --checkpoint-every 2)
      base_epochs=200; finetune_epochs=60 ;;
    *) echo "$exp_name: profile must be quick or full, got '$profile'" >&2; exit 2 ;;
  esac
  mkdir -p "$work/models" "$work/eval"
  rows=()
  echo "$exp_name ($profile profile) in $work" >&2
}

exp_data() {  # SENSORS [SIMULATE ARGS...]: training and held-out test rooms from disjoint seeds
  local sensors="$1"; shift
  local n=$((scenes_train + scenes_val))
  [ -d "$work/rooms" ] || "$bin" simulate --scenes "$n" --seed 1000 --sensors "$sensors" --frames "$frames" \
      "${size[@]}" --split "$(python3 -c "print(f'{$scenes_train/$n:.6f},{$scenes_val/$n:.6f},0')")" \
      --out "$work/rooms" -q "$@"
  [ -d "$work/test" ] || "$bin" simulate --scenes "$scenes_test" --seed 2000 --sensors "$sensors" \
      --frames "$frames" "${size[@]}" --split 0,0,1 --out "$work/test" -q "$@"
}

exp_train() {  # NAME TRAIN ARGS...: $work/models/NAME.pt, trained or resumed (seed 0 unless given;
  # the callers give --epochs: $base_epochs from scratch, $finetune_epochs from another model)
  local name="$1"; shift
  local out="$work/models/$name.pt"
  if [ -f "$out" ]; then
    "$bin" train --resume --out "$out" -q
  else
    echo "semfuse train --data $work/rooms ${train_common[*]} $* --out $out" > "$work/models/$name.command"
    "$bin" train --data "$work/rooms" "${train_common[@]}" "$@" --out "$out" -q
  fi
}

exp_base() {  # NAME SENSOR: a single-sensor network (standard fusion, the experiment's full
  # ground truth). The Kinect's is the shipped models/kinect.standard.pt, which the campaign
  # trained from scratch on the same rooms (seed 1000; a WORKDIR that already holds NAME keeps
  # it); every other sensor's starts from it and is fine-tuned $finetune_epochs epochs on that
  # sensor's data: a network from scratch costs 200 epochs (2–3 h here), and the data term it
  # reads is the same kind of volume whatever the sensor.
  local name="$1" sensor="$2"
  local shipped="$here/models/kinect.standard.pt"
  if [ "$sensor" = kinect ]; then
    [ -f "$work/models/$name.pt" ] || [ -f "$work/models/$name.best.pt" ] || cp "$shipped" "$work/models/$name.best.pt"
  else
    exp_train "$name" --sensors "$sensor" --epochs "$finetune_epochs" --init-from "$shipped"
  fi
}

exp_model() {  # NAME: the checkpoint to evaluate (the best validation's when there is one)
  if [ -f "$work/models/$1.best.pt" ]; then echo "$work/models/$1.best.pt"; else echo "$work/models/$1.pt"; fi
}

exp_row() {  # ROW VERB ARGS...: VERB (fuse | reconstruct) on every test room, then scored
  local row="$1" verb="$2"; shift 2
  local room dir
  for room in "$work"/test/scene_*; do
    dir="$work/eval/$row/$(basename "$room")"
    [ -f "$dir/metrics.json" ] && continue
    "$bin" "$verb" --dataset "$room" --out "$dir" --force -q "$@"
    "$bin" eval --pred "$dir" --gt "$room" > "$dir/eval.txt"
  done
  rows+=("$row")
}

exp_table() {  # [--paper ROW=VALUES ...]: the table of every row, written to $work/table.md too
  python3 "$here/scripts/summarize_metrics.py" "$work/eval" "${rows[@]}" "$@" | tee "$work/table.md"
}
