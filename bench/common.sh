# Shared set-up of the bench scripts (sourced from the repository root):
# a release build, a scratch directory removed on exit (with the server, if
# one was started), the load average, CPU seconds of a process, and a local
# `spp serve --cores 2` whose URL lands in $url.
cargo build --release -q
bin=./target/release/spp
work=$(mktemp -d)
server=
trap '[ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$work"' EXIT
load() { sed -E 's/.*load average: //' <<< "$(uptime)"; }
# CPU seconds from /proc/<pid>/stat: utime + stime (own threads), or with
# "children" cutime + cstime (waited-for descendants).
cpu() {
  awk -v tck="$(getconf CLK_TCK)" -v which="${2:-own}" '{
    sub(/.*\) /, ""); o = (which == "children") ? 14 : 12
    printf "%.2f", ($o + $(o + 1)) / tck }' "/proc/$1/stat"
}
start_server() {
  $bin serve --data-dir "$work/data" --bind 127.0.0.1:0 --cores 2 > "$work/serve.out" 2> "$work/serve.log" &
  server=$!
  until grep -q listening "$work/serve.out" 2>/dev/null; do sleep 0.1; done
  url=$(sed -n 's/.*listening on //p' "$work/serve.out")
}
