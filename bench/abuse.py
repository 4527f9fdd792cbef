#!/usr/bin/env python3
"""The service probed as a hostile or careless client would, on loopback.

Starts `spp serve` (the binary given) on a fresh data directory and runs
classes of requests against it: malformed bodies, bad ids and methods,
hostile headers, 200 concurrent submissions, 600 discrepancy posts
followed by downloads, 300 idle sockets, slow clients, 40 concurrent input
decks of an s = 0.1 mm job (peak RSS), and SIGKILL in the middle of a POST
followed by a restart. Prints one table: per class the cases, answers
2xx/3xx, 4xx with a {code, message} JSON body, 4xx without one, 5xx,
hangs (no answer within 20 s) and failed checks, then the figures.

Usage: bench/abuse.py BINARY [--seed N]. Exit status 1 if any 5xx, hang
or failed check occurred.
"""

import json
import os
import random
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor

TIMEOUT = 20.0


class Server:
    def __init__(self, binary, data, extra=()):
        self.binary, self.data, self.extra = binary, data, list(extra)
        self.proc = None
        self.port = None

    def start(self, cores=1):
        log = open(self.data + ".log", "a")
        self.proc = subprocess.Popen(
            [self.binary, "serve", "--data-dir", self.data, "--bind", "127.0.0.1:0",
             "--cores", str(cores)] + self.extra,
            stdout=subprocess.PIPE, stderr=log, text=True)
        line = self.proc.stdout.readline()
        m = re.search(r":(\d+)\s*$", line)
        if not m:
            raise SystemExit(f"unexpected first line {line!r}; see {self.data}.log")
        self.port = int(m.group(1))

    def kill(self, sig=signal.SIGKILL):
        self.proc.send_signal(sig)
        self.proc.wait()

    def rss_mb(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024
        return 0.0


def request(port, method, path, body=b"", headers=None, host=None, raw=None, timeout=TIMEOUT):
    """One request on a fresh connection: (status, headers, body) or None on
    a hang; status 0 when the server closed the connection without an
    answer."""
    if raw is None:
        h = {"Host": f"127.0.0.1:{port}" if host is None else host, "Connection": "close"}
        h.update(headers or {})
        if body or method in ("POST", "PUT", "PATCH"):
            h.setdefault("Content-Length", str(len(body)))
        head = f"{method} {path} HTTP/1.1\r\n" + "".join(f"{k}: {v}\r\n" for k, v in h.items())
        raw = head.encode("latin-1", "replace") + b"\r\n" + body
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        try:
            s.sendall(raw)
        except (BrokenPipeError, ConnectionResetError):
            pass  # answered (413) before the body was all sent
        out = bytearray()  # not bytes +=: the decks are hundreds of MB
        deadline = time.monotonic() + timeout
        while True:
            s.settimeout(max(0.01, deadline - time.monotonic()))
            try:
                chunk = s.recv(65536)
            except socket.timeout:
                return None
            except ConnectionResetError:
                break
            if not chunk:
                break
            out += chunk
    finally:
        s.close()
    if not out:
        return (0, {}, b"")
    head, _, rest = bytes(out).partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    try:
        status = int(lines[0].split()[1])
    except (IndexError, ValueError):
        status = 0
    hdrs = {}
    for l in lines[1:]:
        k, _, v = l.partition(":")
        hdrs[k.strip().lower()] = v.strip()
    if hdrs.get("transfer-encoding") == "chunked":
        rest = dechunk(rest)
    return (status, hdrs, rest)


def dechunk(b):
    out = bytearray()
    b = memoryview(b)
    while b:
        end = bytes(b[:32]).find(b"\r\n")
        if end < 0:
            break
        size, b = bytes(b[:end]), b[end + 2:]
        try:
            n = int(size.split(b";")[0], 16)
        except ValueError:
            break
        if n == 0:
            break
        out += b[:n]
        b = b[n + 2:]
    return bytes(out)


class Tally:
    COLUMNS = ("cases", "2xx/3xx", "4xx JSON", "4xx no JSON", "closed", "5xx", "hangs",
               "failed checks")

    def __init__(self):
        self.rows = {}
        self.notes = []
        self.lock = threading.Lock()

    def add(self, cls, answer, check=True):
        with self.lock:
            row = self.rows.setdefault(cls, dict.fromkeys(self.COLUMNS, 0))
            row["cases"] += 1
            if not check:
                row["failed checks"] += 1
            if answer is None:
                row["hangs"] += 1
                return
            status, hdrs, body = answer
            if status == 0:
                row["closed"] += 1  # closed without an answer (a timeout's way)
            elif status < 400:
                row["2xx/3xx"] += 1
            elif status >= 500:
                row["5xx"] += 1
                self.notes.append(f"{cls}: {status} {body[:200]!r}")
            elif is_json_error(hdrs, body):
                row["4xx JSON"] += 1
            else:
                row["4xx no JSON"] += 1
                self.notes.append(f"{cls}: {status} without a JSON body {body[:80]!r}")

    def print(self):
        w = max(len(c) for c in self.rows) + 2
        print("| class".ljust(w + 2) + " | " + " | ".join(self.COLUMNS) + " |")
        print("|" + "-" * (w + 1) + "|" + "|".join("-" * (len(c) + 2) for c in self.COLUMNS) + "|")
        for cls, row in self.rows.items():
            cells = " | ".join(str(row[c]).rjust(len(c)) for c in self.COLUMNS)
            print(f"| {cls}".ljust(w + 2) + f" | {cells} |")

    def bad(self):
        return sum(r["5xx"] + r["hangs"] + r["failed checks"] for r in self.rows.values())


def is_json_error(hdrs, body):
    if not hdrs.get("content-type", "").startswith("application/json"):
        return False
    try:
        v = json.loads(body)
    except ValueError:
        return False
    return isinstance(v, dict) and isinstance(v.get("code"), str) and isinstance(v.get("message"), str)


def ramp(lx=1, hc=1.8, header=""):
    lines = [f"# lx = {lx}", f"# hc = {hc}", "# speed = 0.05"] + ([header] if header else [])
    for i in range(201):
        d = 0.01 * i
        f = max(d - 0.5, 0.0)
        lines.append(f"{d:.3f}, {0.2 * f:.5f}, {0.1 * f:.5f}")
    return "\n".join(lines) + "\n"


JSON = {"Content-Type": "application/json"}


def mutations(rng):
    """Malformed or hostile sweep and discrepancy bodies."""
    good = {"name": "fuzz", "base": {"mesh_size": 1.0, "u_max": 0.02}}
    values = [None, True, -1, 0, -0.0, 1e308, -1e308, 5e-324, 1e-300, 2 ** 64, "1", "",
              [], {}, [1, 2], "\u0000", "a" * 5000, 0.5, 3.0, 100.0, 1e9]
    fields = ["lx", "hc", "mu", "shear_modulus", "bulk_ratio", "mesh_size", "substrate_element",
              "pillar_height", "u_max", "speed", "adhesion_work", "adhesion_range",
              "shear_strength", "tip_contact", "stop_at_snap", "nope"]
    text = json.dumps(good)
    for _ in range(1500):
        k = rng.randrange(12)
        if k == 0:
            body = text[:rng.randrange(len(text))].encode()
        elif k == 1:
            b = bytearray(text.encode())
            for _ in range(rng.randrange(1, 5)):
                b[rng.randrange(len(b))] = rng.randrange(256)
            body = bytes(b)
        elif k == 2:
            spec = {"name": "fuzz", "base": {rng.choice(fields): rng.choice(values)}}
            body = json.dumps(spec).encode()
        elif k == 3:
            spec = {"name": "fuzz", "grid": {rng.choice(fields): [rng.choice(values) for _ in range(rng.randrange(0, 4))]}}
            body = json.dumps(spec).encode()
        elif k == 4:
            body = ('{"name": "a", "base": {"mu": 0.4, "mu": 0.5}}').encode()
        elif k == 5:
            body = json.dumps(["fuzz", {"mu": 0.4}]).encode()
        elif k == 6:
            name = rng.choice(["\u0000", "\u001b[31m", "\ud7ff", "a\u0007", "\t", " ", "x" * 300, "<svg>&"])
            body = json.dumps({"name": name, "base": good["base"]}).encode()
        elif k == 7:
            depth = rng.randrange(100, 5000)
            body = ("[" * depth + "]" * depth).encode()
        elif k == 8:
            body = json.dumps({"name": "fuzz", "grid": {"hc": [1.0 + 0.001 * i for i in range(40)], "lx": [0.5 + 0.01 * i for i in range(40)]}}).encode()
        elif k == 9:
            files = [{"name": f"r{i}", "text": ramp()} for i in range(rng.choice([0, 1, 25, 40]))]
            body = json.dumps({"files": files, "mesh_size": rng.choice([0.05, 1.0, 7, -0.0]),
                               "final_substrate_element": rng.choice([0.01, 3.0, 1e9])}).encode()
            yield ("/v1/discrepancy", body)
            continue
        elif k == 10:
            f = ramp(header=rng.choice(["# radius = 2", "# speed = 0", "# speed = 1e-300", "# lx = 2", "# hc = -1"]))
            body = json.dumps({"files": [{"name": "r", "text": f}]}).encode()
            yield ("/v1/discrepancy", body)
            continue
        else:
            body = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
        yield (rng.choice(["/v1/sweeps", "/v1/sweeps", "/v1/discrepancy", "/v1/sweeps/1/cancel"]), body)


def bad_ids(rng):
    routes = ["/v1/sweeps/{id}", "/v1/sweeps/{id}/jobs", "/v1/sweeps/{id}/cancel",
              "/v1/sweeps/{id}/results.h5", "/v1/sweeps/{id}/plot.svg", "/v1/jobs/{id}",
              "/v1/jobs/{id}/result.h5", "/v1/jobs/{id}/history.csv", "/v1/jobs/{id}/plot.svg",
              "/v1/jobs/{id}/model.inp", "/v1/discrepancy/{id}", "/v1/discrepancy/{id}/report.json",
              "/v1/discrepancy/{id}/report.md", "/v1/nope/{id}", "/v1/health", "/metrics"]
    ids = ["+1", "-1", "01", "0", "99999999999999999999", "1.0", "1e3", "%00", "%FF", "..%2F..",
           "%E2%82%AC", "abc", "1;2", "1%20", "%2B1", "18446744073709551616", "9" * 400]
    methods = ["GET", "POST", "PUT", "DELETE", "PATCH", "OPTIONS", "TRACE", "FOO"]
    for _ in range(500):
        path = rng.choice(routes).replace("{id}", rng.choice(ids))
        if rng.random() < 0.2:
            path += "?" + rng.choice(["limit=0", "limit=-1", "before=x", "element=X", "a=%FF", "limit=1&limit=2"])
        yield (rng.choice(methods), path)


def header_cases(port):
    body = json.dumps({"name": "h", "base": {"mesh_size": 1.0, "u_max": 0.02}}).encode()
    own = f"127.0.0.1:{port}"
    cases = []
    for ct in ["text/plain", "application/x-www-form-urlencoded", "multipart/form-data; boundary=x",
               "", "application/jsonx", "text/json", "application/json; charset=latin1"]:
        cases.append(dict(method="POST", path="/v1/sweeps", body=body,
                          headers={"Content-Type": ct} if ct else {}))
    for origin in ["http://evil.example", "null", "http://127.0.0.1", "https://localhost:1",
                   f"http://{own}.evil.example", "file://", "chrome-extension://x"]:
        cases.append(dict(method="POST", path="/v1/sweeps", body=body,
                          headers=dict(JSON, Origin=origin)))
    for host in ["evil.example", f"evil.example:{port}", "127.0.0.1", "localhost:1", "", "[::1",
                 f"127.0.0.1:{port}@evil", "a" * 3000]:
        cases.append(dict(method="GET", path="/v1/health", host=host))
        cases.append(dict(method="POST", path="/v1/sweeps/1/cancel", body=b"{}", headers=JSON, host=host))
    for key in ["", "x" * 300, "\u00e9"]:
        cases.append(dict(method="POST", path="/v1/sweeps", body=body,
                          headers=dict(JSON, **{"Idempotency-Key": key})))
    cases.append(dict(method="POST", path="/v1/sweeps", body=b"{",
                      headers=dict(JSON, **{"Content-Length": "5000000000"})))
    cases.append(dict(method="POST", path="/v1/sweeps", body=b"x" * (2 << 20), headers=JSON))
    cases.append(dict(method="POST", path="/v1/sweeps", body=body,
                      headers=dict(JSON, **{"Transfer-Encoding": "chunked", "Content-Length": "3"})))
    return cases


def count_sweeps(port, prefix=""):
    """Sweeps whose name starts with `prefix`."""
    n, before = 0, None
    while True:
        q = "/v1/sweeps?limit=100" + (f"&before={before}" if before else "")
        page = json.loads(request(port, "GET", q)[2])
        n += sum(s["name"].startswith(prefix) for s in page["sweeps"])
        before = page["next_before"]
        if not before:
            return n


def main():
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    binary = os.path.abspath(sys.argv[1])
    seed = int(sys.argv[sys.argv.index("--seed") + 1]) if "--seed" in sys.argv else 1
    rng = random.Random(seed)
    work = tempfile.mkdtemp(prefix="spp-abuse-")
    data = os.path.join(work, "data")
    srv = Server(binary, data, ["--header-timeout", "2", "--upload-timeout", "3", "--shutdown-grace", "3"])
    srv.start(cores=1)
    port = srv.port
    t = Tally()
    figures = []

    # A finished job to download.
    spec = json.dumps({"name": "base", "base": {"mesh_size": 1.0, "u_max": 0.02}}).encode()
    created = json.loads(request(port, "POST", "/v1/sweeps", spec, JSON)[2])
    job = created["jobs"][0]
    while json.loads(request(port, "GET", f"/v1/jobs/{job}")[2])["state"] != "succeeded":
        time.sleep(0.2)
    # From here on nothing is solved: accepted bodies queue jobs only.
    srv.kill(signal.SIGTERM)
    srv.start(cores=0)
    port = srv.port

    with ThreadPoolExecutor(16) as pool:
        futs = [pool.submit(request, port, "POST", p, b, JSON) for p, b in mutations(rng)]
        for f in futs:
            t.add("malformed bodies", f.result())
        futs = [pool.submit(request, port, m, p, b"{}", JSON) for m, p in bad_ids(rng)]
        for f in futs:
            a = f.result()
            t.add("bad ids, methods, queries", a)
        for c in header_cases(port):
            a = request(port, c["method"], c["path"], c.get("body", b""), c.get("headers"), c.get("host"))
            host = c.get("host")
            ok = a is not None and (a[0] >= 400 or host in (None, f"127.0.0.1:{port}"))
            t.add("hostile headers", a, ok)
    sweeps_before = count_sweeps(port)

    # 200 concurrent submissions: 100 distinct, 100 sharing 10 Idempotency-Keys.
    def submit(i):
        body = {"name": f"c{i}", "base": {"mesh_size": 1.0, "u_max": 0.02, "hc": 1.0 + 0.01 * (i % 100)}}
        headers = dict(JSON)
        if i >= 100:
            headers["Idempotency-Key"] = f"k{i % 10}"
            body = {"name": f"k{i % 10}", "base": {"mesh_size": 1.0, "u_max": 0.02}}
        return request(port, "POST", "/v1/sweeps", json.dumps(body).encode(), headers)
    with ThreadPoolExecutor(200) as pool:
        answers = list(pool.map(submit, range(200)))
    for a in answers:
        t.add("200 concurrent submissions", a, a is not None and a[0] == 201)
    created = count_sweeps(port) - sweeps_before
    ok = created == 110
    t.add("200 concurrent submissions", (200, {}, b""), ok)
    figures.append(f"200 concurrent submissions: {created} sweeps created (expected 110: 100 distinct, 10 keys)")

    # 600 discrepancy posts, then downloads.
    wf = json.dumps({"files": [{"name": "ramp.txt", "text": ramp()}], "mesh_size": 1.0,
                     "substrate_element": 3.0}).encode()
    t0 = time.monotonic()
    with ThreadPoolExecutor(50) as pool:
        answers = list(pool.map(lambda _: request(port, "POST", "/v1/discrepancy", wf, JSON), range(600)))
    for a in answers:
        t.add("600 workflow posts", a, a is not None and a[0] == 202)
    figures.append(f"600 workflow posts: {time.monotonic() - t0:.1f} s")
    for path in [f"/v1/jobs/{job}/result.h5", f"/v1/jobs/{job}/history.csv",
                 f"/v1/jobs/{job}/model.inp", "/v1/health", "/v1/discrepancy/600"]:
        t0 = time.monotonic()
        a = request(port, "GET", path)
        took = time.monotonic() - t0
        t.add("downloads after 600 posts", a, a is not None and a[0] == 200 and took < 1.0)
        figures.append(f"after 600 posts: GET {path}: {a[0] if a else 'hang'} in {took:.3f} s")

    # 300 idle sockets, then /v1/health.
    idle = [socket.create_connection(("127.0.0.1", port)) for _ in range(300)]
    worst = 0.0
    for _ in range(10):
        t0 = time.monotonic()
        a = request(port, "GET", "/v1/health")
        worst = max(worst, time.monotonic() - t0)
        t.add("300 idle sockets", a, a is not None and a[0] == 200)
    t.add("300 idle sockets", (200, {}, b""), worst < 0.1)
    figures.append(f"/v1/health beside 300 idle sockets: at most {1000 * worst:.1f} ms")
    time.sleep(3)
    closed = 0
    for s in idle:
        s.settimeout(0.5)
        try:
            closed += s.recv(1) == b""
        except (socket.timeout, ConnectionResetError):
            pass
        s.close()
    figures.append(f"idle sockets closed by the header timeout (2 s) after 3 s: {closed} of 300")
    t.add("300 idle sockets", (200, {}, b""), closed == 300)

    # Slow clients: a head never finished, a body never sent.
    t0 = time.monotonic()
    a = request(port, "GET", "/v1/health", raw=b"GET /v1/health HTTP/1.1\r\nHost: x", timeout=10)
    t.add("slow clients", a, a is not None and a[0] == 0)
    figures.append(f"half-sent head: closed after {time.monotonic() - t0:.1f} s")
    t0 = time.monotonic()
    a = request(port, "POST", "/v1/sweeps", raw=(
        f"POST /v1/sweeps HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n"
        "Content-Length: 1000\r\n\r\n{\"name\"").encode(), timeout=10)
    t.add("slow clients", a, a is not None and a[0] == 408)
    figures.append(f"body never sent: {a[0] if a else 'hang'} after {time.monotonic() - t0:.1f} s")
    srv.kill(signal.SIGTERM)

    # 40 concurrent input decks of an s = 0.1 mm job: peak RSS.
    srv.start(cores=0)
    port = srv.port
    fine = json.dumps({"name": "fine", "base": {"mesh_size": 0.1, "substrate_element": 0.1}}).encode()
    fine_job = json.loads(request(port, "POST", "/v1/sweeps", fine, JSON)[2])["jobs"][0]
    peak = [srv.rss_mb()]
    base_rss = peak[0]
    done = threading.Event()

    def sample():
        while not done.is_set():
            peak[0] = max(peak[0], srv.rss_mb())
            time.sleep(0.05)
    sampler = threading.Thread(target=sample)
    sampler.start()
    t0 = time.monotonic()
    with ThreadPoolExecutor(40) as pool:
        answers = list(pool.map(lambda _: request(port, "GET", f"/v1/jobs/{fine_job}/model.inp", timeout=600), range(40)))
    done.set()
    sampler.join()
    served = [a for a in answers if a and a[0] == 200]
    busy = [a for a in answers if a and a[0] == 429 and "retry-after" in a[1]]
    for a in answers:
        t.add("40 concurrent s = 0.1 decks", a, a is not None and a[0] in (200, 429))
    t.add("40 concurrent s = 0.1 decks", (200, {}, b""), peak[0] < 2048 and len(served) >= 1)
    size = len(served[0][2]) / 1e6 if served else 0
    figures.append(
        f"40 concurrent model.inp (s = 0.1 mm): {len(served)} served ({size:.0f} MB each), "
        f"{len(busy)} got 429 with Retry-After, {time.monotonic() - t0:.1f} s; peak RSS "
        f"{peak[0]:.0f} MB (idle {base_rss:.0f} MB)")
    srv.kill(signal.SIGTERM)

    # SIGKILL in the middle of a POST, then a restart: nothing half-stored.
    for i in range(5):
        srv.start(cores=0)
        port = srv.port
        n0 = count_sweeps(port, "half")
        s = socket.create_connection(("127.0.0.1", port))
        body = json.dumps({"name": f"half{i}", "base": {"mesh_size": 1.0}})
        s.sendall((f"POST /v1/sweeps HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nContent-Type: application/json\r\n"
                   f"Content-Length: {len(body)}\r\n\r\n{body[:len(body) // 2]}").encode())
        time.sleep(0.2)
        srv.kill(signal.SIGKILL)
        s.close()
        srv.start(cores=0)
        port = srv.port
        a = request(port, "GET", "/v1/health")
        n1 = count_sweeps(port, "half") if a and a[0] == 200 else -1
        t.add("SIGKILL mid-POST, restart", a, n1 == n0)
        srv.kill(signal.SIGTERM)

    print(f"spp abuse suite (seed {seed}); load average {os.getloadavg()}")
    t.print()
    print()
    for f in figures:
        print(f"- {f}")
    for n in sorted(set(t.notes))[:30]:
        print(f"  note: {n}")
    sys.exit(1 if t.bad() else 0)


if __name__ == "__main__":
    main()
