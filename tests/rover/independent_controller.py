#!/usr/bin/env python3
"""An independent docs/interfaces.md §7 joint controller, written from the spec with Python's
standard library only (no libmodbus, no vgm code), so vgm-roverd is tested against a controller
it did not grow up with. Moves take --move-s seconds; every joint arrives together.

Prints "independent-controller ready port=N" when listening."""
import argparse, socket, socketserver, struct, sys, threading, time

parser = argparse.ArgumentParser()
parser.add_argument("--joints", type=int, default=5)
parser.add_argument("--move-s", type=float, default=0.2)
parser.add_argument("--limit-rad", type=float, default=3.0)
# What a refused target leaves in the state register: 3 (fault), or 0 (idle) with the fault code
# set, as some controllers report it; either way the fault code says joint limit.
parser.add_argument("--fault-state", choices=["fault", "idle"], default="fault")
args = parser.parse_args()

lock = threading.Lock()
n = args.joints
holding = [0] * (10 + 2 * n)
state = {"state": 0, "seq": 0, "fault": 0, "q": [0.0] * n, "start": [0.0] * n,
         "target": [0.0] * n, "t0": 0.0, "moves": 0, "writes": 0}


def decode(hi, lo):
    v = (hi << 16) | lo
    return (v - (1 << 32) if v & 0x80000000 else v) * 1e-6


def advance():
    if state["state"] != 1:
        return
    f = min(1.0, (time.monotonic() - state["t0"]) / args.move_s)
    state["q"] = [a + f * (b - a) for a, b in zip(state["start"], state["target"])]
    if f >= 1.0:
        state["state"] = 2


def command():
    cmd, seq = holding[0], holding[1]
    if cmd == 1 and seq == state["seq"]:
        return  # the same move again (a retried write): no second motion
    state["seq"] = seq
    if cmd == 1:
        target = [decode(holding[10 + 2 * i], holding[11 + 2 * i]) for i in range(n)]
        if any(abs(t) > args.limit_rad for t in target):
            state["state"], state["fault"] = (3 if args.fault_state == "fault" else 0), 1
            return
        # Lenient on purpose: it moves even with a fault code set; not moving then is the
        # daemon's job.
        state.update(state=1, start=list(state["q"]), target=target, t0=time.monotonic())
        state["moves"] += 1
        print(f"move started {state['moves']}", file=sys.stderr, flush=True)
    elif cmd == 2:
        if state["state"] == 1:
            state["state"] = 0
    elif cmd == 3:
        state["state"], state["fault"] = 0, 0
    elif cmd != 0:
        state["state"], state["fault"] = 3, 3


def inputs():
    regs = [0] * (10 + 2 * n)
    regs[0], regs[1], regs[2], regs[3] = state["state"], state["seq"], state["fault"], n
    for i, q in enumerate(state["q"]):
        v = int(round(q * 1e6)) & 0xFFFFFFFF
        regs[10 + 2 * i], regs[11 + 2 * i] = v >> 16, v & 0xFFFF
    return regs


class Handler(socketserver.BaseRequestHandler):
    def handle(self):
        sock = self.request
        while True:
            header = self.read(sock, 7)
            if header is None:
                return
            tid, proto, length, unit = struct.unpack(">HHHB", header)
            pdu = self.read(sock, length - 1)
            if pdu is None:
                return
            sock.sendall(struct.pack(">HHHB", tid, proto, 0, unit)[:4] + self.answer(pdu, unit))

    @staticmethod
    def read(sock, size):
        data = b""
        while len(data) < size:
            chunk = sock.recv(size - len(data))
            if not chunk:
                return None
            data += chunk
        return data

    def answer(self, pdu, unit):
        def frame(body):
            return struct.pack(">HB", len(body) + 1, unit) + body

        def error(function, code):
            return frame(bytes([function | 0x80, code]))

        function = pdu[0]
        with lock:
            advance()
            if function in (0x03, 0x04):
                address, count = struct.unpack(">HH", pdu[1:5])
                regs = holding if function == 0x03 else inputs()
                if count < 1 or address + count > len(regs):
                    return error(function, 2)
                values = regs[address:address + count]
                return frame(bytes([function, 2 * count]) + struct.pack(">%dH" % count, *values))
            if function == 0x10:
                address, count, size = struct.unpack(">HHB", pdu[1:6])
                if address + count > len(holding) or size != 2 * count:
                    return error(function, 2)
                holding[address:address + count] = struct.unpack(">%dH" % count, pdu[6:6 + size])
                state["writes"] += 1
                if address == 0:
                    command()
                return frame(pdu[:5])
            return error(function, 1)


class Server(socketserver.ThreadingTCPServer):
    allow_reuse_address = True
    daemon_threads = True


server = Server(("127.0.0.1", 0), Handler)
print("independent-controller ready port=%d" % server.server_address[1], flush=True)
try:
    server.serve_forever()
except KeyboardInterrupt:
    pass
