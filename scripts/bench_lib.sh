# Shared by scripts/bench_scale.sh and scripts/bench_scale_liggghts.sh (sourced, not run).
#
# bench_binary: builds examples/throughput and copies it to $BIN (unless BUILD=0 and $BIN
# exists), so rebuilding the crate during a measurement does not touch the binary timed.
# warm_ckpt F SKIN WARM: the checkpoint of drum size F after WARM untimed steps from the
# lattice with skin SKIN (m), in target/bench_scale/ (`throughput --warm-checkpoint` writes
# it where absent and restores it where present).
BENCH_DIR=target/bench_scale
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
