# Developer shortcuts (https://github.com/casey/just)
fmt:
    cargo fmt --all
clippy:
    cargo clippy --workspace --all-targets
# The MPI feature's code (needs scripts/mpi-setup.sh); .ci/run runs it after the tests.
clippy-mpi:
    cargo clippy --workspace --all-targets --features radiosity-cli/mpi --locked -- -D warnings
test:
    scripts/test
bench:
    cargo run --release -p radiosity-cli -- bench pipeline
    cargo run --release -p radiosity-cli -- bench rays
render:
    cargo run --release -p radiosity-cli -- render
