"""The error-code table of the protocol, grouped by kind in the high byte.

0x01xx link, 0x02xx upload, 0x03xx file / validation, 0x04xx machine fault, 0x05xx operator /
state. Codes are carried by ERROR messages, FAULT events and link REJECT frames; they are part
of the protocol (drivers/PROTOCOL.md lists them) and never renumbered.
"""

from __future__ import annotations

import enum


class ErrorGroup(enum.IntEnum):
    LINK = 0x01
    UPLOAD = 0x02
    FILE = 0x03
    MACHINE = 0x04
    OPERATOR = 0x05


class ErrorCode(enum.IntEnum):
    # link
    UNKNOWN_TYPE = 0x0101
    BAD_PAYLOAD = 0x0102
    VERSION_MISMATCH = 0x0103
    NOT_IDENTIFIED = 0x0104
    LINK_TIMEOUT = 0x0105
    NOT_AUTHORISED = 0x0106
    # upload
    NO_UPLOAD = 0x0201
    OFFSET_GAP = 0x0202
    TOO_LARGE = 0x0203
    VERIFY_MISMATCH = 0x0204
    NOT_VERIFIED = 0x0205
    STORAGE_FULL = 0x0206
    BAD_NAME = 0x0207
    # file / validation
    BAD_HEADER = 0x0301
    BAD_SIZE = 0x0302
    OPTION_RANGE = 0x0303
    BAD_RUN_LENGTH = 0x0304
    WIDER_THAN_BED = 0x0305
    NO_FILE = 0x0306
    # machine fault
    NO_YARN = 0x0401
    TRANSFER_MISALIGNED = 0x0402
    RACK_LIMIT = 0x0403
    TOO_MANY_LOOPS = 0x0404
    LOOP_DROPPED = 0x0405
    YARN_BREAK = 0x0406
    STALLED = 0x0407
    REBOOTED = 0x0408
    MACHINE_RULE = 0x0409
    JAM = 0x040A
    YARN_OUT = 0x040B
    DOOR_OPEN = 0x040C
    # operator / state
    WRONG_STATE = 0x0501
    ABORTED = 0x0502
    BAD_START_COURSE = 0x0503
    BUSY = 0x0504


DESCRIPTIONS: dict[ErrorCode, str] = {
    ErrorCode.UNKNOWN_TYPE: "message kind not known to the receiver",
    ErrorCode.BAD_PAYLOAD: "message payload does not match the layout of its kind",
    ErrorCode.VERSION_MISMATCH: "protocol major versions differ",
    ErrorCode.NOT_IDENTIFIED: "request before the HELLO / IDENT exchange",
    ErrorCode.LINK_TIMEOUT: "the peer stopped acknowledging",
    ErrorCode.NOT_AUTHORISED: "HELLO without the machine's shared token (or a wrong one)",
    ErrorCode.NO_UPLOAD: "chunk, verify or commit without an UPLOAD_BEGIN",
    ErrorCode.OFFSET_GAP: "chunk offset beyond the bytes received so far",
    ErrorCode.TOO_LARGE: "file larger than the machine's store accepts",
    ErrorCode.VERIFY_MISMATCH: "received length or SHA-256 differs from the announced one",
    ErrorCode.NOT_VERIFIED: "commit before a successful verify",
    ErrorCode.STORAGE_FULL: "no room left in the machine's file store",
    ErrorCode.BAD_NAME: "file name empty, too long or with a path separator",
    ErrorCode.BAD_HEADER: ".dat header magic or bounds wrong",
    ErrorCode.BAD_SIZE: ".dat sizes inconsistent with its header",
    ErrorCode.OPTION_RANGE: ".dat option value out of range",
    ErrorCode.BAD_RUN_LENGTH: ".dat run-length data does not decode to width x height",
    ErrorCode.WIDER_THAN_BED: "pattern wider than the needle bed",
    ErrorCode.NO_FILE: "start without a committed file",
    ErrorCode.NO_YARN: "knit with no yarn carrier in",
    ErrorCode.TRANSFER_MISALIGNED: "transfer between needles that do not face each other",
    ErrorCode.RACK_LIMIT: "racking beyond the machine's limit",
    ErrorCode.TOO_MANY_LOOPS: "too many loops stacked on one needle",
    ErrorCode.LOOP_DROPPED: "loop dropped while held",
    ErrorCode.YARN_BREAK: "yarn broke",
    ErrorCode.STALLED: "machine stopped responding mid-job",
    ErrorCode.REBOOTED: "machine restarted; volatile state lost",
    ErrorCode.MACHINE_RULE: "instruction the machine cannot do (another bed rule; the reason "
                            "names it)",
    ErrorCode.JAM: "carriage jammed; an operator must clear it before the job resumes",
    ErrorCode.YARN_OUT: "a carrier's yarn cone is empty",
    ErrorCode.DOOR_OPEN: "a safety door was opened; the machine stopped",
    ErrorCode.WRONG_STATE: "request not allowed in the machine's current state",
    ErrorCode.ABORTED: "job aborted by the operator",
    ErrorCode.BAD_START_COURSE: "start course outside 1..number of courses",
    ErrorCode.BUSY: "machine held by another host (read-only status only)",
}


def group_of(code: int) -> ErrorGroup | None:
    """The group of a code (None for a code outside every group)."""
    try:
        return ErrorGroup(code >> 8)
    except ValueError:
        return None


def describe(code: int) -> str:
    """``"0x0406 machine/yarn-break: yarn broke"``, also for codes this side does not know."""
    group = group_of(code)
    gname = group.name.lower() if group else "unknown-group"
    try:
        known = ErrorCode(code)
    except ValueError:
        return f"0x{code:04X} {gname}: unknown code"
    return f"0x{code:04X} {gname}/{known.name.lower().replace('_', '-')}: {DESCRIPTIONS[known]}"
