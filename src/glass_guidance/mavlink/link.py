"""A MAVLink link for ``glass fly`` and ``glass sim-vehicle``: connection, heartbeat, commands,
message intervals and MAVLink 2 signing, over pymavlink's ``mavutil.mavlink_connection`` (so
``udpin:HOST:PORT``, ``udpout:HOST:PORT``, ``tcp:HOST:PORT``, ``tcpin:...`` and serial ports
work as in MAVProxy).
"""

from __future__ import annotations

import hashlib
import os
import struct
import time
from pathlib import Path
from typing import Any

__all__ = ["require_pymavlink", "MISSING_EXTRA", "load_signing_key", "open_link", "Link",
           "RESULT_NAMES"]

#: the one-line message when the optional extra is missing
MISSING_EXTRA = ("pymavlink is not installed: MAVLink needs the optional extra, "
                 "pip install 'glass-guidance[mavlink]'")

#: MAV_RESULT names (common.xml)
RESULT_NAMES = {0: "ACCEPTED", 1: "TEMPORARILY_REJECTED", 2: "DENIED", 3: "UNSUPPORTED",
                4: "FAILED", 5: "IN_PROGRESS", 6: "CANCELLED"}


def require_pymavlink() -> Any:
    """``pymavlink.mavutil``, or ``ValueError`` with :data:`MISSING_EXTRA` (one line)."""
    try:
        from pymavlink import mavutil
    except ImportError:
        raise ValueError(MISSING_EXTRA) from None
    return mavutil


def load_signing_key(path: str | os.PathLike) -> bytes:
    """The 32-byte MAVLink 2 signing key in ``path``.

    The file holds 32 raw bytes, or 64 hexadecimal digits, or a passphrase (any other text:
    the key is its SHA-256, as MAVProxy's ``signing setup`` does). The key is never printed;
    errors name the file only (``ValueError``, one line).
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ValueError(f"--signing-key {p}: cannot read ({exc.strerror or exc})") from None
    if len(raw) == 32:
        return raw
    text = raw.strip()
    if not text:
        raise ValueError(f"--signing-key {p}: empty key file")
    try:
        if len(text) == 64:
            return bytes.fromhex(text.decode("ascii"))
    except (UnicodeDecodeError, ValueError):
        pass
    return hashlib.sha256(text).digest()


def open_link(url: str, *, source_system: int, source_component: int,
              signing_key: bytes | None = None) -> Link:
    """Open ``url`` with pymavlink as MAVLink 2, optionally signed (see :class:`Link`)."""
    os.environ.setdefault("MAVLINK20", "1")
    mavutil = require_pymavlink()
    try:
        conn = mavutil.mavlink_connection(url, source_system=source_system,
                                          source_component=source_component, dialect="common",
                                          autoreconnect=False)
    except ImportError as exc:  # a serial port without pyserial
        raise ValueError(f"--connect {url}: needs the missing module {exc.name!r} (a serial "
                         "port needs pyserial: pip install pyserial)") from None
    except (OSError, ValueError) as exc:
        raise ValueError(f"--connect {url}: cannot open ({exc})") from None
    return Link(conn, mavutil, signing_key)


class Link:
    """A pymavlink connection with the few things the bridge and the test vehicle need.

    With a signing key every outgoing message is signed and only correctly signed messages
    are accepted (pymavlink drops the rest); :attr:`unsigned_rejected` counts the unsigned or
    wrongly signed ones seen.
    """

    def __init__(self, conn: Any, mavutil: Any, signing_key: bytes | None) -> None:
        self.conn = conn
        self.mavutil = mavutil
        self.m = mavutil.mavlink
        self.unsigned_rejected = 0
        self._last_heartbeat = -1.0
        self._tlog: Any = None
        if signing_key is not None:
            conn.setup_signing(signing_key, sign_outgoing=True,
                               allow_unsigned_callback=self._reject_unsigned)

    def _reject_unsigned(self, mav: Any, msg_id: int) -> bool:
        self.unsigned_rejected += 1
        return False

    @property
    def mav(self) -> Any:
        """The pymavlink ``MAVLink`` object (its ``*_send`` methods)."""
        return self.conn.mav

    def recv(self, timeout: float = 0.0) -> Any:
        """The next message (``None`` when none arrives within ``timeout`` [s]); bad data and
        rejected signatures are skipped."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                msg = self.conn.recv_msg()
            except (ConnectionError, OSError):
                msg = None
            if msg is not None:
                if msg.get_type() == "BAD_DATA":
                    continue
                if self._tlog is not None:
                    self._tlog.write(struct.pack(">Q", int(time.time() * 1e6) & ~3)
                                     + msg.get_msgbuf())
                return msg
            left = deadline - time.monotonic()
            if left <= 0.0:
                return None
            self.conn.select(min(left, 0.01))

    def heartbeat(self, mav_type: int, autopilot: int, base_mode: int = 0,
                  custom_mode: int = 0, system_status: int | None = None) -> None:
        """Send one HEARTBEAT."""
        status = self.m.MAV_STATE_ACTIVE if system_status is None else system_status
        self.mav.heartbeat_send(mav_type, autopilot, base_mode, custom_mode, status)

    def heartbeat_due(self, now: float, period: float = 1.0) -> bool:
        """True (and the clock restarted) when ``period`` [s] has passed since the last time."""
        if now - self._last_heartbeat >= period:
            self._last_heartbeat = now
            return True
        return False

    def command_long(self, target_system: int, target_component: int, command: int,
                     *params: float) -> None:
        """Send ``COMMAND_LONG`` (missing parameters are 0)."""
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        self.mav.command_long_send(target_system, target_component, command, 0, *p[:7])

    def set_message_interval(self, target_system: int, target_component: int, msg_id: int,
                             rate_hz: float) -> None:
        """``MAV_CMD_SET_MESSAGE_INTERVAL`` for message ``msg_id`` at ``rate_hz``."""
        self.command_long(target_system, target_component,
                          self.m.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / rate_hz)

    def command_name(self, command: int) -> str:
        """``MAV_CMD_*`` name of a command number."""
        entry = self.m.enums["MAV_CMD"].get(command)
        return entry.name if entry is not None else f"command {command}"

    def close(self) -> None:
        """Close the connection and the ``.tlog`` if one is recorded (idempotent)."""
        try:
            self.conn.close()
        except OSError:
            pass
        if self._tlog is not None:
            self._tlog.close()
            self._tlog = None

    def record_tlog(self, path: str | os.PathLike) -> None:
        """Record every message received from now on as a ``.tlog`` (an 8-byte big-endian
        timestamp [µs] before each message, as MAVProxy writes it)."""
        self._tlog = open(path, "wb")  # noqa: SIM115 - closed by close()
