# Developer shortcuts (https://github.com/casey/just)
fmt:
    cargo fmt --all
clippy:
    cargo clippy --workspace --all-targets
test:
    scripts/test
bench:
    cargo run --release -p radiosity-cli -- bench pipeline
    cargo run --release -p radiosity-cli -- bench rays
render:
    cargo run --release -p radiosity-cli -- render
