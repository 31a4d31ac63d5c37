# Every exrdeep* tool in BIN against hostile input: every file of ../shared/data/damaged, a truncated and a bit-flipped copy of a good file, a flat (non-deep) EXR, a
# non-EXR file, a missing file, an unwritable output folder and a full disk. Each must exit 1
# with exactly one line on stderr naming the file, leave nothing behind in the output folder and
# leave its inputs unchanged; a usage error exits 2.
#   test_robustness_matrix.sh BIN DATA SCRATCH    (DAMAGED_STRIDE=N: every Nth damaged file, 1;
#                                                  MATRIX_JOBS=N: tools run N at a time, 2)
source "$(dirname "$0")/lib.sh"
start=$SECONDS
good="$SOURCE/samples/intersection.exr"
good2="$SOURCE/samples/two_surfaces.exr"
in="$SCRATCH/in" out="$SCRATCH/out"
mkdir -p "$in" "$out"

# --- The hostile inputs ---
size=$(stat -c %s "$good")
head -c $((size / 2)) "$good" > "$in/truncated.exr"
cp "$good" "$in/flipped.exr"
# One byte in the middle of the compressed sample data, inverted: zlib's checksum catches it.
at=$((size * 3 / 4))
byte=$(od -An -tu1 -j $at -N1 "$good" | tr -d ' ')
printf "$(printf '\\%03o' $((255 ^ byte)))" | dd of="$in/flipped.exr" bs=1 seek=$at conv=notrunc status=none
flat="$DATA/openexr-images/LowResLeftView_composited.exr"
printf 'This is a text file that only has an .exr name.\n' > "$in/notes.exr"
missing="$in/no_such_file.exr"
mkfifo "$in/pipe.exr"    # opening a pipe waits for a writer: must be refused, not hang
mkdir "$in/folder.exr"
damaged=()
i=0
for f in "$DATA"/damaged/*; do
  [ $((i % ${DAMAGED_STRIDE:-1})) -eq 0 ] && damaged+=("$f")
  i=$((i + 1))
done
hostile=("$in/truncated.exr" "$in/flipped.exr" "$flat" "$in/notes.exr" "$missing" "$in/pipe.exr"
         "$in/folder.exr" "${damaged[@]}")

# --- How each tool is called: IN stands for the input under test, OUT for the output ---
# exrdeepen reads flat images, not deep ones: its good input is a flat EXR, and the flat EXR
# case is skipped for it.
tools=()
for t in "$BIN"/exrdeep*; do
  [ -x "$t" ] && tools+=("$(basename "$t")")
done
# A flat beauty of the good file, for exrdeeprecolor.
flat_good="$in/good_flat.exr"
[ -x "$BIN/exrdeepflatten" ] && "$BIN/exrdeepflatten" "$good" -o "$flat_good" --no-depth 2> /dev/null
args_for() { # tool -> arguments, one a line
  case $1 in
    exrdeepinfo) printf '%s\n' IN ;;
    exrdeepview) printf '%s\n' IN --check ;; # a server: --check opens the file and exits
    exrdeepmerge) printf '%s\n' "$good2" IN -o OUT ;; # the bad input second: it must be named
    exrdeepholdout) printf '%s\n' IN "$good2" -o OUT ;;
    exrdeepedit) printf '%s\n' IN -o OUT --set-matte ;;
    exrdeeptransform) printf '%s\n' IN -o OUT --translate 1.5,-2 ;;
    exrdeeprecolor) printf '%s\n' IN "$flat_good" -o OUT ;;
    exrdeepdefocus) printf '%s\n' IN -o OUT --focus-distance 5 --quiet ;; # its report goes to stderr
    exrdeepflatten | exrdeepcollapse) printf '%s\n' IN -o OUT ;;
    *) printf '%s\n' IN -o OUT ;; # a new tool: the common shape, checked on a good file below
  esac
}
writes_output() { args_for "$1" | grep -qx OUT; }
# Fills ARGS for tool $1 with input $2 and output $3.
make_args() {
  if [ "${TEMPLATE_TOOL:-}" != "$1" ]; then mapfile -t TEMPLATE < <(args_for "$1"); TEMPLATE_TOOL=$1; fi
  ARGS=()
  local a
  for a in "${TEMPLATE[@]}"; do
    case $a in IN) ARGS+=("$2") ;; OUT) ARGS+=("$3") ;; *) ARGS+=("$a") ;; esac
  done
}

# Checksums of the given regular files (reading a pipe would wait). The hostile and good inputs
# are summed before and after each tool's cases (all_sums), the good one around the disk cases.
inputs_sum() {
  local f files=()
  for f in "$@"; do [ -f "$f" ] && files+=("$f"); done
  [ ${#files[@]} -eq 0 ] || { sha256sum "${files[@]}" 2>/dev/null || true; }
}
all_sums() { inputs_sum "$good" "$good2" "$flat_good" "${hostile[@]}"; }
# LISTING=the names in folder $1, one string, without starting a process (this runs ~2,000 times).
list_dir() {
  local f
  LISTING=
  shopt -s dotglob nullglob
  for f in "$1"/*; do LISTING+="${f##*/} "; done
  shopt -u dotglob nullglob
}

# run_case TOOL INPUT OUTDIR NAMED [WRAPPER...]: runs the tool on INPUT writing into OUTDIR and
# checks exit status 1, one stderr line containing NAMED, OUTDIR unchanged, inputs unchanged.
run_case() {
  local tool=$1 input=$2 dir=$3 named=$4
  shift 4
  local what="$tool ${input##*/} -> ${dir##*/}"
  make_args "$tool" "$input" "$dir/result.exr"
  local before_list rc=0
  list_dir "$dir"
  before_list=$LISTING
  "$@" timeout 60 "$BIN/$tool" "${ARGS[@]}" > /dev/null 2> "$SCRATCH/stderr.txt" || rc=$? # 124: a hang
  check_result "$what" "$rc" "$named"
  list_dir "$dir"
  [ "$LISTING" = "$before_list" ] || fail "$what: left files behind: $LISTING"
}
check_result() { # WHAT RC NAMED, with the tool's stderr in $SCRATCH/stderr.txt
  local err="$SCRATCH/stderr.txt" lines
  mapfile -t lines < "$err"
  if [ "$2" -ne 1 ]; then fail "$1: exit status $2, expected 1"; printf '%s\n' "${lines[@]:0:5}"; return; fi
  if [ ${#lines[@]} -ne 1 ]; then fail "$1: stderr has ${#lines[@]} lines"; printf '%s\n' "${lines[@]:0:5}"; return; fi
  if [[ ${lines[0]} != *"$3"* ]]; then fail "$1: stderr does not name $3: ${lines[0]}"; return; fi
  pass "$1"
}

# --- A file system that is full, and a folder that cannot be written ---
# Real ones where this user may mount (root, or a user namespace: unshare -rm); otherwise the
# folder is chmod 555 (not for root, who ignores it) and the full disk is simulated with
# `ulimit -f` (writes past 1 KB fail with EFBIG; SIGXFSZ ignored so the tool sees the error).
can_mount=0
if unshare -rm sh -c "mount -t tmpfs -o size=16k tmpfs '$out'" 2>/dev/null; then can_mount=1; fi
echo "info: real tmpfs mounts in a private namespace: $([ $can_mount = 1 ] && echo yes || echo no)"
# in_full_fs TOOL INPUT: the tool writes into a full 16 KB tmpfs over $out/full.
full_fs_case() {
  local tool=$1 input=$2 what="$1 $(basename "$2") -> full disk" rc=0 before_sum
  local dir="$out/full"
  mkdir -p "$dir"
  make_args "$tool" "$input" "$dir/result.exr"
  before_sum=$(inputs_sum "$input")
  if [ $can_mount = 1 ]; then
    # In the namespace: mount, fill to the last byte, run, list what is left.
    unshare -rm bash -c '
      dir=$1 list=$2; shift 2
      mount -t tmpfs -o size=16k tmpfs "$dir" || exit 99
      cat /dev/zero > "$dir/filler" 2> /dev/null
      rc=0; "$@" > /dev/null 2> "'"$SCRATCH"'/stderr.txt" || rc=$?
      ls -A "$dir" | grep -vx filler > "$list"; exit $rc' _ "$dir" "$SCRATCH/left.txt" \
      timeout 60 "$BIN/$tool" "${ARGS[@]}" || rc=$?
  else
    (trap '' XFSZ; ulimit -f 1; exec "$BIN/$tool" "${ARGS[@]}") > /dev/null 2> "$SCRATCH/stderr.txt" || rc=$?
    ls -A "$dir" > "$SCRATCH/left.txt"
  fi
  check_result "$what" "$rc" "$dir/result.exr"
  [ ! -s "$SCRATCH/left.txt" ] || fail "$what: left files behind: $(tr '\n' ' ' < "$SCRATCH/left.txt")"
  [ "$(inputs_sum "$input")" = "$before_sum" ] || fail "$what: an input changed"
}
readonly_case() {
  local tool=$1 input=$2 dir="$out/readonly"
  mkdir -p "$dir"
  if [ $can_mount = 1 ]; then
    # A read-only mount stops root as well; the listing is taken inside the namespace.
    local what="$tool $(basename "$input") -> read-only folder" rc=0 before_sum
    make_args "$tool" "$input" "$dir/result.exr"
    before_sum=$(inputs_sum "$input")
    unshare -rm bash -c '
      dir=$1 list=$2; shift 2
      mount -t tmpfs -o ro,size=16k tmpfs "$dir" || exit 99
      rc=0; "$@" > /dev/null 2> "'"$SCRATCH"'/stderr.txt" || rc=$?
      ls -A "$dir" > "$list"; exit $rc' _ "$dir" "$SCRATCH/left.txt" \
      timeout 60 "$BIN/$tool" "${ARGS[@]}" || rc=$?
    check_result "$what" "$rc" "$dir/result.exr"
    [ ! -s "$SCRATCH/left.txt" ] || fail "$what: left files behind"
    [ "$(inputs_sum "$input")" = "$before_sum" ] || fail "$what: an input changed"
  elif [ "$(id -u)" -ne 0 ]; then
    chmod 555 "$dir"
    run_case "$tool" "$input" "$dir" "$dir/result.exr"
    chmod 755 "$dir"
  else
    echo "info: $tool: no way to make a folder read-only for root here; case skipped"
  fi
}

# --- The matrix: one tool a subshell (own scratch and output folders), MATRIX_JOBS at a time ---
matrix_for() {
  local tool=$1 rc
  SCRATCH="$SCRATCH/$tool" out="$out/$tool" failures=0
  mkdir -p "$SCRATCH" "$out"
  # The tool must work on a good file in the shape used here (a new tool not in args_for fails
  # here until it is added).
  local good_in=$good
  [ "$tool" = exrdeepen ] && good_in=$flat_good
  make_args "$tool" "$good_in" "$out/good_result.exr"
  if ! "$BIN/$tool" "${ARGS[@]}" > /dev/null 2> "$SCRATCH/stderr.txt"; then
    fail "$tool: does not run as '$tool $(args_for "$tool" | tr '\n' ' ')' on a good file: $(head -1 "$SCRATCH/stderr.txt")"
    return 1
  fi
  rm -f "$out/good_result.exr"
  local sums_before
  sums_before=$(all_sums)
  for f in "${hostile[@]}"; do
    [ "$tool" = exrdeepen ] && [ "$f" = "$flat" ] && continue
    run_case "$tool" "$f" "$out" "$f"
  done
  # Usage: an unknown option exits 2.
  rc=0
  "$BIN/$tool" --no-such-option > /dev/null 2> "$SCRATCH/stderr.txt" || rc=$?
  check "$tool: usage error exits 2" [ "$rc" -eq 2 ]
  [ "$(all_sums)" = "$sums_before" ] || fail "$tool: an input changed: $(diff <(echo "$sums_before") <(all_sums) | grep '^>' | head -3)"
  if writes_output "$tool"; then
    readonly_case "$tool" "$good_in"
    full_fs_case "$tool" "$good_in"
  fi
  [ "$failures" -eq 0 ]
}
logs="$SCRATCH/logs"
mkdir -p "$logs"
for tool in "${tools[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "${MATRIX_JOBS:-2}" ]; do wait -n || true; done
  ( matrix_for "$tool" ) > "$logs/$tool.log" 2>&1 &
done
wait
for tool in "${tools[@]}"; do cat "$logs/$tool.log"; done
failures=$(cat "$logs"/*.log | grep -c '^FAIL' || true)
echo "info: ${#tools[@]} tools x $((${#hostile[@]} + 3)) cases in $((SECONDS - start)) s"
finish
