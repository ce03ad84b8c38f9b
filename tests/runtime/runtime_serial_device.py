"""A FriWalk board played on the far end of a pseudo-terminal, for the SerialWalkerIO tests.

The thread answers the line protocol of :mod:`sharewalk.runtime.serial` with a scenario's
simulated plant and user (a :class:`SimulatedWalkerIO` on a :class:`SimClock`, one plant
step of ``dt`` per read request): it integrates the rear wheels' angles from the plant's
motion and reports them as encoder counts. ``mode`` makes it misbehave from read number
``after`` on: ``"silent"`` (stops answering), ``"garbage"`` (a malformed state line),
``"error"`` (an ``E`` line), ``"partial"`` (half a line), ``"drop"`` (stops applying
commands: its ``ack`` stays), ``"sequence"`` (answers with the wrong request number).
"""

import math
import os
import select
import threading
import tty

import numpy as np

from sharewalk.contract import Command
from sharewalk.runtime.simulated import SimClock, SimulatedWalkerIO


class DeviceEmulator(threading.Thread):
    def __init__(self, scenario, *, mode="ok", after=10**9, loc_every=0, ticks_per_rev=4096, seed=None):
        super().__init__(daemon=True)
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)  # no echo, no line editing: a plain byte pipe, as a USB serial adapter
        self.port_name = os.ttyname(self.slave)
        self.clock = SimClock()
        self.io = SimulatedWalkerIO.from_scenario(scenario, clock=self.clock, seed=seed)
        self.geometry = scenario.walker.geometry
        self.mode, self.after, self.loc_every, self.tpr = mode, after, loc_every, ticks_per_rev
        self.angles = [0.0, 0.0]
        self.reads = 0
        self.ack = 0
        self.commands = []
        self.releases = 0
        self.halt = threading.Event()
        self.last_obs = None

    def send(self, text):
        os.write(self.master, text.encode("ascii"))

    def run(self):
        buf = b""
        while not self.halt.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.02)
            if not ready:
                continue
            try:
                data = os.read(self.master, 4096)
            except OSError:
                return
            buf += data
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                self.handle(line.decode("ascii").strip())

    def handle(self, line):
        verb, _, rest = line.partition(" ")
        if verb == "R":
            self.reads += 1
            bad = self.reads > self.after
            if bad and self.mode == "silent":
                return
            if self.reads > 1:
                self.clock.advance(self.io.dt)
            obs = self.io.read()
            self.last_obs = obs
            motion = self.io.motion
            if motion is not None and self.reads > 1:
                r, b, dt = self.geometry.wheel_radius, self.geometry.axle_length, self.io.dt
                v, om = float(motion.v[0]), float(motion.omega[0])
                self.angles[0] += (v + 0.5 * b * om) * dt / r
                self.angles[1] += (v - 0.5 * b * om) * dt / r
            ticks = [round(a * self.tpr / (2 * math.pi)) for a in self.angles]
            n = int(rest) + (1 if bad and self.mode == "sequence" else 0)
            out = f"S r={n} t={obs.t!r} ack={self.ack} enc_r={ticks[0]} enc_l={ticks[1]}"
            if obs.phi is not None:
                out += f" phi={float(obs.phi[0])!r} phi_rate={float(obs.phi_rate[0])!r}"
            if self.loc_every and (self.reads - 1) % self.loc_every == 0:
                x, y, th = self.io.pose
                out += f" loc={x!r},{y!r},{th!r}"
            if bad and self.mode == "garbage":
                out = f"S r={n} t=0.5 ack=oops enc_r=1"
            elif bad and self.mode == "error":
                out = "E overcurrent on the right rear motor"
            elif bad and self.mode == "partial":
                self.send(out[: len(out) // 2])
                return
            self.send(out + "\n")
        elif verb == "C":
            words = rest.split()
            seq = int(words[0])
            values = {k: float(v) for k, v in (w.split("=") for w in words[1:])}
            one = lambda k: np.array([values.pop(k)])  # noqa: E731
            command = Command(authority=one("authority"), omega=one("omega"),
                              curvature=one("curvature") if "curvature" in values else None,
                              actuators={k: np.array([v]) for k, v in values.items()})
            self.commands.append(command)
            if self.mode == "drop" and self.reads > self.after:
                return
            self.io.write(command)
            self.ack = seq
        elif verb == "X":
            self.releases += 1
            self.io.release()
            self.send("K\n")

    def stop(self):
        self.halt.set()
        self.join(timeout=2)
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass
