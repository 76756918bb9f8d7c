# Shared by the bench_*.sh scripts (sourced, not run).
#
# require_liggghts: exits with the install command where `liggghts` is not on the PATH.
# require_count NAME...: each named variable must hold a whole number of at least 1 (REPS=0
# would otherwise print an empty table and a median of nothing); exits with a message.
# temp_work: makes the work directory $work and removes it when the script exits, however it
# exits (KEEP=1 keeps it and says where).
# bench_binary: builds examples/throughput and copies it to $BIN (unless BUILD=0 and $BIN
# exists), so rebuilding the crate during a measurement does not touch the binary timed.
# warm_ckpt F SKIN WARM: the checkpoint of drum size F after WARM untimed steps from the
# lattice with skin SKIN (m), in target/bench_scale/ (`throughput --warm-checkpoint` writes
# it where absent and restores it where present).
BENCH_DIR=target/bench_scale
require_liggghts() {
    if ! command -v liggghts >/dev/null; then
        echo "liggghts not found: apt-get install -y --no-install-recommends liggghts" >&2
        exit 1
    fi
}
require_count() {
    local name
    for name in "$@"; do
        if ! [[ ${!name} =~ ^[0-9]+$ ]] || ((10#${!name} < 1)); then
            echo "$name must be a whole number of at least 1, got '${!name}'" >&2
            exit 2
        fi
    done
}
temp_work() {
    work=$(mktemp -d)
    if [[ -n ${KEEP:-} ]]; then echo "work dir $work (kept)"; else trap 'rm -rf "$work"' EXIT; fi
}
BIN=${BIN:-target/bench/throughput}
bench_binary() {
    if [[ ! -x $BIN || ${BUILD:-1} == 1 ]]; then
        cargo build --release --example throughput
        mkdir -p "$(dirname "$BIN")"
        cp -f target/release/examples/throughput "$BIN.new"
        mv -f "$BIN.new" "$BIN"
    fi
    mkdir -p "$BENCH_DIR"
}
warm_ckpt() {
    echo "$BENCH_DIR/warm_F${1}_w${3}$([[ $2 == 3e-4 ]] || echo "_skin$2").ckpt"
}
