"""Pushing the tables to a controller over OPC UA (asyncua client), as one hand-over.

asyncua is the ``opcua`` extra (``pip install 'seqopt[opcua]'``) and is imported only
when a push runs; without it :func:`require_asyncua` says so in one line.

Each exported drive's table goes to one node, in order: the first ``--node`` receives the
first drive's table (the schedule's order, or the order given with ``--drives``). Tables
exported with a stop schedule go to one more node each (``--stop-node``, in the same
order; by default beside the drive's ``--node``: its string identifier with the last
dot-separated part replaced by the block's stop table, ``ns=4;s=PLC_PRG.fbStart.aTab_D1``
gives ``ns=4;s=PLC_PRG.fbStart.aStop_D1``). A table node must be a writable array of
Float (IEC REAL); a plain list of Python floats would go out as Double, which a REAL node
refuses, so the values are sent as a Float variant.

The controller must never start from a mix of new and old tables, so the push writes two
more nodes, which the exported function block (:mod:`seqopt.export.st`) declares beside
its tables:

* the valid flag, a Boolean (``bTablesValid``, BOOL), and
* the checksum, a UInt32 (``dwTablesCrc``, DWORD): :func:`seqopt.export.st.tables_crc32`
  of all the tables as written (start, then stop), which the block recomputes before it
  starts or stops.

Tables exported with a model whose drives share the load (speed-controlled drives and
slaves) carry the block's share settings (:func:`seqopt.export.st.sharing_parameters`:
``rKp_<drive>``, ``rRatio_<drive>``, ...); the push writes each to a Float (IEC REAL)
scalar node, by default beside the first table node with the block's output name
(``ns=4;s=PLC_PRG.fbStart.rRatio_head_1``); ``--share-node NAME=NODE`` names one
explicitly. They are written after the tables and before the checksum, so a push that
fails part way leaves the flag cleared.

By default the flag and the checksum sit beside the first table node: its string identifier with the last
dot-separated part replaced by the block's variable name (``ns=4;s=PLC_PRG.fbStart.aTab_D1``
gives ``ns=4;s=PLC_PRG.fbStart.bTablesValid`` and ``...dwTablesCrc``; an identifier without
a dot is replaced whole). ``--flag-node`` and ``--checksum-node`` name them explicitly; a
numeric, GUID or opaque first node id needs both.

The hand-over:

1. every node is checked before anything is written: it exists; a table holds Float, is
   one-dimensional, its declared ArrayDimensions (when given) and its current value (when
   not empty) have the table's length; the flag holds a Boolean and the checksum a UInt32
   scalar, a share setting a Float scalar; AccessLevel and UserAccessLevel both allow writing. The transport limits the
   server announced (MaxMessageSize, MaxChunkCount, its receive buffer) and its
   MaxNodesPerWrite and MaxArrayLength (when it publishes them) decide how the tables are
   split over Write requests; a table that cannot fit in one request is refused here;
2. the flag is cleared (its own request, answered before anything else is sent);
3. the tables are written, as few to a request as the limits allow, then the share
   settings (one request);
4. the checksum is written, then
5. the flag is set.

A failure at any step leaves the flag cleared (or, in step 2, unchanged and nothing else
written), so the block refuses to start until a push completes; the one-line
:class:`PushError` says which step failed, why, and what the controller holds. A request
not answered within ``--timeout`` has an unknown outcome (the server may still carry it
out); the message says so and what is known about the flag. SIGINT and SIGTERM during
:func:`push_tables` end the push the same way, with exit status 128 + the signal number.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import signal
import socket
import threading
from dataclasses import dataclass
from urllib.parse import urlparse

import numpy as np

from seqopt.errors import InputError, SeqoptError
from seqopt.export.st import (CHECKSUM_NAME, FLAG_NAME, STOP_TABLE_PREFIX, iec_identifiers,
                              sharing_parameters, tables_crc32)
from seqopt.export.tables import SampledSchedule

DEFAULT_TIMEOUT_S = 5.0
MAX_TIMEOUT_S = 600.0
"""Longest connection and request timeout, s (asyncio cannot wait for an infinite one)."""

# OPC UA transport: a chunk's message header (12 bytes), symmetric security header (4) and
# sequence header (8); the request header's session token is not in the size estimate, so
# a request gets this much room on top of its encoded size
_CHUNK_OVERHEAD = 24
_REQUEST_SLACK = 128
_CURRENT_WRITE = 1 << 1  # AccessLevel bit CurrentWrite (OPC UA Part 3, 8.57)


class PushError(SeqoptError):
    """The controller could not be reached or refused the tables."""


def require_asyncua() -> None:
    """Refuse, in one line, a push without the OPC UA client (the ``opcua`` extra)."""
    try:
        import asyncua  # noqa: F401
    except ImportError:
        raise SeqoptError("seqopt push needs the OPC UA client asyncua, which is not "
                          "installed: pip install 'seqopt[opcua]'") from None


def check_endpoint(endpoint: str) -> str:
    """``endpoint`` if it reads ``opc.tcp://HOST[:PORT][/path]``, else an InputError."""
    try:
        url = urlparse(endpoint)
        _ = url.port  # raises ValueError for a port that is not a number in range
    except ValueError as exc:
        raise InputError(endpoint, "--endpoint", f"not a valid URL ({exc})") from None
    if url.scheme != "opc.tcp" or not url.hostname:
        raise InputError(endpoint, "--endpoint", "expected opc.tcp://HOST:PORT")
    return endpoint


def _parse_node(text: str, option: str):
    require_asyncua()
    from asyncua import ua

    try:
        return ua.NodeId.from_string(text)
    except (ValueError, TypeError, ua.UaError):
        raise InputError(text, option, "not an OPC UA node id (e.g. ns=2;s=Name or "
                                       "ns=4;i=1001)") from None


def _parse_nodes(nodes: list[str], sampled: SampledSchedule, option: str = "--node"):
    """The node ids, one per exported drive, as asyncua NodeIds."""
    names = [t.name for t in sampled.tables]
    if len(nodes) != len(names):
        raise InputError("", option, f"{len(nodes)} node(s) for {len(names)} drive(s) "
                                     f"({', '.join(names)}): give one {option} per drive, in "
                                     f"that order")
    return [_parse_node(text, option) for text in nodes]


def stop_table_nodes(nodes: list[str], sampled: SampledSchedule,
                     stop_nodes: list[str] | None = None) -> list[str]:
    """The stop tables' node ids: none without stop tables; else as given, or each beside
    its drive's table node (see the module doc). InputError when a default cannot be
    derived, or stop nodes are given for tables without a stop."""
    if sampled.stop is None:
        if stop_nodes:
            raise InputError(stop_nodes[0], "--stop-node", "the tables have no stop tables "
                                                           "(export with --stop)")
        return []
    if stop_nodes:
        _parse_nodes(list(stop_nodes), sampled, "--stop-node")
        return list(stop_nodes)
    require_asyncua()
    from asyncua import ua

    idents = iec_identifiers([t.name for t in sampled.tables])
    out = []
    for text, nid, ident in zip(nodes, _parse_nodes(nodes, sampled), idents):
        if nid.NodeIdType != ua.NodeIdType.String:
            raise InputError(text, "--stop-node", "no default beside a non-string node id: "
                                                  "give --stop-node")
        head, dot, _ = nid.Identifier.rpartition(".")
        out.append(ua.NodeId(f"{head}{dot}{STOP_TABLE_PREFIX}{ident}",
                             nid.NamespaceIndex).to_string())
    return out


def _beside_first(nodes: list[str], name: str, option: str) -> str:
    """The node id beside the first table node: its string identifier with the last
    dot-separated part replaced by ``name``; InputError naming ``option`` when the first
    node id is not a string one."""
    from asyncua import ua

    first = _parse_node(nodes[0], "--node") if nodes else None
    if first is None or first.NodeIdType != ua.NodeIdType.String:
        raise InputError(nodes[0] if nodes else "", option,
                         f"no default beside a non-string node id: give {option}")
    head, dot, _ = first.Identifier.rpartition(".")
    return ua.NodeId(f"{head}{dot}{name}", first.NamespaceIndex).to_string()


def parse_share_nodes(items: list[str] | None) -> dict[str, str]:
    """``--share-node NAME=NODE`` arguments as a dict; InputError for one without ``=``."""
    out = {}
    for item in items or []:
        name, eq, node = item.partition("=")
        if not eq or not name.strip() or not node.strip():
            raise InputError(item, "--share-node", "expected NAME=NODE, e.g. "
                                                   "rRatio_head_1=ns=4;s=PLC_PRG.rRatio")
        out[name.strip()] = node.strip()
    return out


def share_nodes(nodes: list[str], sampled: SampledSchedule,
                given: dict[str, str] | None = None) -> list[tuple[str, str, float]]:
    """The share settings to write: (block output name, node id, value) per parameter of
    :func:`seqopt.export.st.sharing_parameters`, each node as ``given`` names it or
    beside the first table node (see the module doc). InputError for a given name the
    tables do not carry, or a default that cannot be derived."""
    require_asyncua()
    params = sharing_parameters(sampled)
    given = dict(given or {})
    known = {q.name for q in params}
    for name in given:
        if name not in known:
            carried = ", ".join(sorted(known)) if known else "none (export with a model whose "\
                "drives are speed-controlled or slaves)"
            raise InputError(name, "--share-node", f"the tables carry no share setting "
                                                   f"'{name}' (they carry {carried})")
    out = []
    for q in params:
        if q.name in given:
            _parse_node(given[q.name], "--share-node")
            out.append((q.name, given[q.name], q.value))
        else:
            out.append((q.name, _beside_first(nodes, q.name, "--share-node"), q.value))
    return out


def handover_nodes(nodes: list[str], flag_node: str | None = None,
                   checksum_node: str | None = None) -> tuple[str, str]:
    """The flag and checksum node ids: as given, else derived from the first table node
    (see the module doc). InputError when a default cannot be derived."""
    require_asyncua()
    out = []
    for given, name, option in ((flag_node, FLAG_NAME, "--flag-node"),
                                (checksum_node, CHECKSUM_NAME, "--checksum-node")):
        if given is not None:
            _parse_node(given, option)
            out.append(given)
            continue
        out.append(_beside_first(nodes, name, option))
    return out[0], out[1]


def _connect_reason(exc: BaseException, timeout_s: float) -> str:
    """Why a connection failed, in a few words."""
    if isinstance(exc, (asyncio.TimeoutError, TimeoutError)):
        return f"no answer within {timeout_s:g} s"
    if isinstance(exc, ConnectionRefusedError):
        return "connection refused (is the server running and the port right?)"
    if isinstance(exc, socket.gaierror):
        return "unknown host"
    if isinstance(exc, ConnectionError):
        return "the connection was closed during the OPC UA handshake (not an OPC UA server?)"
    return f"{type(exc).__name__}: {exc}".rstrip(": ")


@dataclass
class _Target:
    """One node to write: what it must hold and the value it gets."""

    text: str
    node_id: object
    role: str  # "table", "flag", "checksum" or "share"
    n_values: int = 0
    variant: object = None
    label: str = ""  # a share setting's block output name


def _status_name(code) -> str:
    try:
        return code.name
    except (AttributeError, KeyError, ValueError):
        return f"status 0x{int(getattr(code, 'value', code)):08X}"


async def _read(client, items):
    """DataValues of (node id, attribute) pairs, in one Read request."""
    from asyncua import ua

    params = ua.ReadParameters()
    params.NodesToRead = [ua.ReadValueId(NodeId=nid, AttributeId=attr) for nid, attr in items]
    params.TimestampsToReturn = ua.TimestampsToReturn.Neither
    return await client.uaclient.read(params)


async def _data_type_name(client, dtype) -> str:
    from asyncua import ua

    try:
        return (await client.get_node(dtype).read_browse_name()).Name
    except (ua.UaError, OSError, asyncio.TimeoutError):
        return dtype.to_string()


async def _check_nodes(client, targets: list[_Target]) -> None:
    """Refuse, before anything is written, a node that is missing, of the wrong type or
    shape, or not writable (see the module doc)."""
    from asyncua import ua

    attrs = (ua.AttributeIds.DataType, ua.AttributeIds.ValueRank,
             ua.AttributeIds.ArrayDimensions, ua.AttributeIds.AccessLevel,
             ua.AttributeIds.UserAccessLevel)
    got = await _read(client, [(t.node_id, a) for t in targets for a in attrs])
    want = {"table": (ua.ObjectIds.Float, "Float (IEC REAL) arrays"),
            "flag": (ua.ObjectIds.Boolean, "a Boolean (IEC BOOL)"),
            "checksum": (ua.ObjectIds.UInt32, "a UInt32 (IEC DWORD or UDINT)"),
            "share": (ua.ObjectIds.Float, "a Float (IEC REAL)")}
    for k, t in enumerate(targets):
        dtype, rank, dims, access, user_access = got[k * len(attrs):(k + 1) * len(attrs)]
        what = "" if t.role == "table" else f"{t.role} "
        if not dtype.StatusCode.is_good():
            raise PushError(f"{what}node {t.text}: {_status_name(dtype.StatusCode)} (does the "
                            f"node exist?); nothing written")
        nid = dtype.Value.Value
        type_id, type_text = want[t.role]
        if (nid.NamespaceIndex, nid.Identifier) != (0, type_id):
            kind = await _data_type_name(client, nid)
            needs = ("the tables are" if t.role == "table" else
                     "a share setting is" if t.role == "share" else f"the {t.role} is")
            raise PushError(f"{what}node {t.text}: BadTypeMismatch, the node holds {kind}; "
                            f"{needs} {type_text}; nothing written")
        rank_v = rank.Value.Value if rank.StatusCode.is_good() else None
        if t.role == "table":
            if rank_v is not None and rank_v not in (1, 0, -2, -3):
                shape = "a single value" if rank_v == -1 else f"{rank_v} dimensions"
                raise PushError(f"node {t.text}: ValueRank {rank_v} ({shape}), not an array "
                                f"of {t.n_values} REALs; nothing written")
            dim_v = dims.Value.Value if dims.StatusCode.is_good() else None
            if dim_v and len(dim_v) == 1 and dim_v[0] and dim_v[0] != t.n_values:
                raise PushError(f"node {t.text}: ArrayDimensions declares {dim_v[0]} values, "
                                f"the table has {t.n_values} (export with the step the PLC "
                                f"array was sized for); nothing written")
        elif rank_v is not None and rank_v not in (-1, -2, -3):
            raise PushError(f"{what}node {t.text}: ValueRank {rank_v}, not a single value; "
                            f"nothing written")
        for level, name in ((access, "AccessLevel"), (user_access, "UserAccessLevel")):
            bits = level.Value.Value if level.StatusCode.is_good() else None
            if bits is not None and not int(bits) & _CURRENT_WRITE:
                who = " for this user" if name == "UserAccessLevel" else ""
                raise PushError(f"{what}node {t.text}: read-only{who} ({name} lacks "
                                f"CurrentWrite); nothing written")
    # the current values, one request each: a table's can be large
    for t in targets:
        (value,) = await _read(client, [(t.node_id, ua.AttributeIds.Value)])
        what = "" if t.role == "table" else f"{t.role} "
        if not value.StatusCode.is_good():
            raise PushError(f"{what}node {t.text}: cannot read its value "
                            f"({_status_name(value.StatusCode)}); nothing written")
        v = value.Value.Value if value.Value is not None else None
        if t.role == "table":
            if v is not None and not isinstance(v, list):
                raise PushError(f"node {t.text}: holds a single value, not an array of "
                                f"{t.n_values} REALs; nothing written")
            if v and len(v) != t.n_values:
                raise PushError(f"node {t.text}: holds {len(v)} values, the table has "
                                f"{t.n_values} (export with the step the PLC array was sized "
                                f"for); nothing written")
        elif isinstance(v, list):
            raise PushError(f"{t.role} node {t.text}: holds an array, not a single value; "
                            f"nothing written")


async def _server_limits(client) -> dict:
    """What the server announced: transport limits from its Acknowledge, and the
    MaxNodesPerWrite / MaxArrayLength it publishes (0: none)."""
    from asyncua import ua

    limits = {"max_message_size": 0, "max_chunk_count": 0, "chunk_size": 0,
              "max_nodes_per_write": 0, "max_array_length": 0}
    transport = getattr(getattr(getattr(client.uaclient, "protocol", None), "_connection",
                                None), "_limits", None)
    if transport is not None:
        limits["max_message_size"] = int(transport.max_message_size or 0)
        limits["max_chunk_count"] = int(transport.max_chunk_count or 0)
        limits["chunk_size"] = int(transport.max_send_buffer or 0)
    caps = ua.ObjectIds
    ids = {"max_nodes_per_write": caps.Server_ServerCapabilities_OperationLimits_MaxNodesPerWrite,
           "max_array_length": caps.Server_ServerCapabilities_MaxArrayLength}
    got = await _read(client, [(ua.NodeId(i, 0), ua.AttributeIds.Value) for i in ids.values()])
    for key, dv in zip(ids, got):
        if dv.StatusCode.is_good() and isinstance(dv.Value.Value, int):
            limits[key] = int(dv.Value.Value)
    return limits


def _write_params(targets: list[_Target]):
    from asyncua import ua

    params = ua.WriteParameters()
    params.NodesToWrite = [ua.WriteValue(NodeId=t.node_id, AttributeId=ua.AttributeIds.Value,
                                         Value=ua.DataValue(t.variant)) for t in targets]
    return params


def _request_size(targets: list[_Target]) -> int:
    """Bytes of the Write request for ``targets`` (encoded body, plus room for the session
    token and the chunks' headers)."""
    from asyncua import ua
    from asyncua.ua.ua_binary import struct_to_binary

    return len(struct_to_binary(ua.WriteRequest(Parameters=_write_params(targets)))) \
        + _REQUEST_SLACK


def _too_big(size: int, limits: dict) -> str:
    """Which announced limit a request of ``size`` bytes breaks ('' if none)."""
    chunk_body = limits["chunk_size"] - _CHUNK_OVERHEAD
    chunks = math.ceil(size / chunk_body) if chunk_body > 0 else 1
    if limits["max_message_size"] and size + chunks * _CHUNK_OVERHEAD > limits["max_message_size"]:
        return f"at most {limits['max_message_size']} bytes (its MaxMessageSize)"
    if limits["max_chunk_count"] and chunks > limits["max_chunk_count"]:
        return (f"at most {limits['max_chunk_count']} chunk(s) of {limits['chunk_size']} "
                f"bytes (its MaxChunkCount)")
    return ""


def _batches(tables: list[_Target], limits: dict) -> list[list[_Target]]:
    """The tables in order, split over as few Write requests as the server's limits allow;
    PushError (nothing written yet) for a table that fits in none."""
    for t in tables:
        if limits["max_array_length"] and t.n_values > limits["max_array_length"]:
            raise PushError(f"node {t.text}: the table has {t.n_values} values, the server "
                            f"takes arrays of at most {limits['max_array_length']} "
                            f"(MaxArrayLength); export with a longer --dt; nothing written")
        limit = _too_big(_request_size([t]), limits)
        if limit:
            raise PushError(f"node {t.text}: the table needs a Write request of about "
                            f"{_request_size([t]) + _CHUNK_OVERHEAD} bytes, the server "
                            f"accepts {limit}; export with a longer --dt or raise the "
                            f"server's limit; nothing written")
    out: list[list[_Target]] = []
    for t in tables:
        if (out and (not limits["max_nodes_per_write"]
                     or len(out[-1]) < limits["max_nodes_per_write"])
                and not _too_big(_request_size(out[-1] + [t]), limits)):
            out[-1].append(t)
        else:
            out.append([t])
    return out


class _Step:
    """Where the push is, for the messages: what is being done and what a failure there
    leaves on the controller."""

    def __init__(self):
        self.doing = "connecting"
        self.leaves = self.refused = "nothing written"
        self.tables_done = 0

    def set(self, doing: str, leaves: str, refused: str | None = None) -> None:
        """``leaves``: the state after a failure with an unknown outcome (no answer, lost
        connection); ``refused``: after the server answered the request with a refusal."""
        self.doing, self.leaves = doing, leaves
        self.refused = leaves if refused is None else refused


async def _write(client, targets: list[_Target], timeout_s: float) -> None:
    """One Write request; _Refused naming the first refused node."""
    statuses = await asyncio.wait_for(client.uaclient.write(_write_params(targets)),
                                      timeout_s)
    for t, status in zip(targets, statuses):
        if not status.is_good():
            raise _Refused(t, status)


class _Refused(Exception):
    def __init__(self, target: _Target, status):
        super().__init__(target.text)
        self.target, self.status = target, status


async def _push(sampled: SampledSchedule, endpoint: str, tables: list[_Target],
                flag: _Target, checksum: _Target, timeout_s: float, step: _Step,
                signals: dict, shares: list[_Target] | None = None):
    """Connect, check every node, hand the tables over (see the module doc), disconnect."""
    from asyncua import Client, ua

    client = Client(endpoint, timeout=timeout_s)
    try:
        await asyncio.wait_for(client.connect(), timeout_s)
    except (OSError, asyncio.TimeoutError, ua.UaError, asyncio.CancelledError) as exc:
        with contextlib.suppress(Exception):
            client.disconnect_socket()
        if isinstance(exc, asyncio.CancelledError):
            _raise_interrupted(endpoint, step, signals)
        raise PushError(f"{endpoint}: cannot connect: {_connect_reason(exc, timeout_s)}") from None
    n = len(tables)
    unset = (f"the valid flag {flag.text} stays cleared, so the PLC does not start from "
             f"these tables; push again")
    try:
        step.set("checking the nodes", "nothing written")
        shares = shares or []
        await _check_nodes(client, tables + shares + [flag, checksum])
        batches = _batches(tables, await _server_limits(client))

        step.set(f"clearing the valid flag {flag.text}",
                 "no table written; the flag's state is unknown",
                 "nothing written, the flag unchanged")
        flag.variant = ua.Variant(False, ua.VariantType.Boolean)
        await _write(client, [flag], timeout_s)

        for k, batch in enumerate(batches):
            names = ", ".join(t.text for t in batch)
            step.set(f"writing the tables (request {k + 1} of {len(batches)}: {names})",
                     f"{step.tables_done} of {n} table(s) confirmed written; {unset}")
            await _write(client, batch, timeout_s)
            step.tables_done += len(batch)

        if shares:
            step.set(f"writing the share settings ({', '.join(t.text for t in shares)})",
                     f"all {n} table(s) written, the share settings unknown; {unset}")
            await _write(client, shares, timeout_s)

        step.set(f"writing the checksum {checksum.text}",
                 f"all {n} table(s){' and the share settings' if shares else ''} written; "
                 f"{unset}")
        await _write(client, [checksum], timeout_s)

        step.set(f"setting the valid flag {flag.text}",
                 "the tables and the checksum are written; whether the flag is set is "
                 "unknown (if it is, the PLC starts from the complete new tables)",
                 f"the tables and the checksum are written; {unset}")
        flag.variant = ua.Variant(True, ua.VariantType.Boolean)
        await _write(client, [flag], timeout_s)
        step.set("disconnecting", "the hand-over was complete (tables, checksum, flag set)")
    except _Refused as exc:
        t = exc.target
        label = ("node" if t.role == "table" else
                 "share node" if t.role == "share" else f"{t.role} node")
        raise PushError(f"{label} {t.text}: write refused ({_status_name(exc.status)}) while "
                        f"{step.doing}; {step.refused}") from None
    except (asyncio.TimeoutError, TimeoutError):
        unknown = ("" if step.doing == "checking the nodes" else
                   ": the outcome is unknown (the server may still carry it out)")
        raise PushError(f"{endpoint}: no answer within {timeout_s:g} s while {step.doing}"
                        f"{unknown}; {step.leaves}") from None
    except asyncio.CancelledError:
        _raise_interrupted(endpoint, step, signals)
    except ua.UaStatusCodeError as exc:
        lost = not _connected(client)
        what = "the connection was closed by the server" if lost else "the server refused it"
        raise PushError(f"{endpoint}: {what} ({type(exc).__name__}) while {step.doing}; "
                        f"{step.leaves}") from None
    except (OSError, ua.UaError) as exc:
        raise PushError(f"{endpoint}: connection lost while {step.doing} "
                        f"({type(exc).__name__}{': ' + str(exc) if str(exc) else ''}); "
                        f"{step.leaves}") from None
    finally:
        await _close(client, timeout_s)
    return (list(zip(table_labels(sampled), [t.text for t in tables]))
            + [(t.label, t.text) for t in shares])


def table_labels(sampled: SampledSchedule) -> list[str]:
    """What each hand-over table is, in order: its drive (``D1``), for a stop table the
    drive and ``stop`` (``D1 stop``)."""
    return [t.name for t in sampled.tables] + (
        [f"{t.name} stop" for t in sampled.stop.tables] if sampled.stop is not None else [])


def _raise_interrupted(endpoint: str, step: _Step, signals: dict):
    """PushError for a signal that cancelled the push (exit status 128 + its number); a
    cancellation from elsewhere goes on."""
    if not signals.get("received"):
        raise asyncio.CancelledError
    name = signal.Signals(signals["received"]).name
    err = PushError(f"{endpoint}: interrupted by {name} while {step.doing}; {step.leaves}")
    err.exit_code = 128 + int(signals["received"])
    raise err from None


def _connected(client) -> bool:
    from asyncua.client.ua_client import UASocketState

    protocol = getattr(client.uaclient, "protocol", None)
    return protocol is not None and getattr(protocol, "state", None) == UASocketState.OPEN


async def _close(client, timeout_s: float) -> None:
    """Close the session if the server still answers; drop the socket in any case."""
    try:
        if _connected(client):
            await asyncio.wait_for(client.disconnect(), timeout_s)
    except (Exception, asyncio.CancelledError):
        pass
    with contextlib.suppress(Exception):
        client.disconnect_socket()


def _targets(sampled: SampledSchedule, nodes: list[str], flag_node: str | None,
             checksum_node: str | None, stop_nodes: list[str] | None = None,
             given_shares: dict[str, str] | None = None):
    """The table (start, then stop), flag, checksum and share-setting targets with their
    values; InputError for bad ids."""
    require_asyncua()
    from asyncua import ua

    node_ids = _parse_nodes(nodes, sampled)
    stop_texts = stop_table_nodes(nodes, sampled, stop_nodes)
    stop_ids = [_parse_node(text, "--stop-node") for text in stop_texts]
    flag_text, checksum_text = handover_nodes(nodes, flag_node, checksum_node)
    options = ["--node"] * len(nodes) + ["--stop-node"] * len(stop_texts)
    tables = []
    for t, label, text, nid, option in zip(sampled.handover_tables, table_labels(sampled),
                                           nodes + stop_texts, node_ids + stop_ids, options):
        values = np.asarray(t.values, dtype=np.float64).astype(np.float32)
        if not np.all(np.isfinite(values)):
            raise InputError("", option, f"table of drive '{label}' holds a value that is "
                                         f"not finite as a REAL")
        tables.append(_Target(text, nid, "table", len(values),
                              ua.Variant([float(v) for v in values], ua.VariantType.Float)))
    crc = tables_crc32([t.values for t in sampled.handover_tables])
    flag = _Target(flag_text, _parse_node(flag_text, "--flag-node"), "flag")
    checksum = _Target(checksum_text, _parse_node(checksum_text, "--checksum-node"),
                       "checksum", variant=ua.Variant(crc, ua.VariantType.UInt32))
    shares = [_Target(text, _parse_node(text, "--share-node"), "share",
                      variant=ua.Variant(float(np.float32(value)), ua.VariantType.Float),
                      label=name)
              for name, text, value in share_nodes(nodes, sampled, given_shares)]
    seen = {}
    for target, option in (list(zip(tables, options)) + [(t, "--share-node") for t in shares]
                           + [(flag, "--flag-node"), (checksum, "--checksum-node")]):
        key = target.node_id.to_string()
        if key in seen:
            raise InputError(target.text, option, f"the same node as {seen[key]}: the tables, "
                                                  f"the share settings, the flag and the "
                                                  f"checksum need one node each")
        seen[key] = f"{target.role} node {target.text}"
    return tables, flag, checksum, shares


async def _run(sampled: SampledSchedule, endpoint: str, nodes: list[str], timeout_s: float,
               flag_node: str | None, checksum_node: str | None, handle_signals: bool,
               stop_nodes: list[str] | None = None,
               given_shares: dict[str, str] | None = None):
    check_endpoint(endpoint)
    if not timeout_s > 0:
        raise InputError("", "--timeout", f"must be positive, got {timeout_s!r}")
    if not timeout_s <= MAX_TIMEOUT_S:
        raise InputError("", "--timeout", f"must be at most {MAX_TIMEOUT_S:g} s, got "
                                          f"{timeout_s!r}")
    tables, flag, checksum, shares = _targets(sampled, nodes, flag_node, checksum_node,
                                              stop_nodes, given_shares)
    step = _Step()
    signals: dict = {}
    installed = []
    if handle_signals:
        loop, task = asyncio.get_running_loop(), asyncio.current_task()

        def on_signal(sig):
            signals.setdefault("received", sig)
            task.cancel()

        for sig in (signal.SIGINT, signal.SIGTERM):
            # a loop outside the main thread (or on Windows) cannot take signal handlers:
            # there the process's own handling stands
            with contextlib.suppress(ValueError, RuntimeError, NotImplementedError):
                loop.add_signal_handler(sig, on_signal, sig)
                installed.append(sig)
    # asyncua logs session and security defaults; the user gets one line, not those
    log = logging.getLogger("asyncua")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        return await _push(sampled, endpoint, tables, flag, checksum, timeout_s, step, signals,
                           shares)
    finally:
        log.setLevel(level)
        for sig in installed:
            with contextlib.suppress(Exception):
                asyncio.get_running_loop().remove_signal_handler(sig)


async def push_tables_async(sampled: SampledSchedule, endpoint: str, nodes: list[str],
                            timeout_s: float = DEFAULT_TIMEOUT_S, flag_node: str | None = None,
                            checksum_node: str | None = None,
                            stop_nodes: list[str] | None = None,
                            share_nodes: dict[str, str] | None = None) -> list[tuple[str, str]]:
    """:func:`push_tables` for callers already inside an event loop (e.g. a notebook);
    signals are left to the caller."""
    return await _run(sampled, endpoint, nodes, timeout_s, flag_node, checksum_node, False,
                      stop_nodes, share_nodes)


def push_tables(sampled: SampledSchedule, endpoint: str, nodes: list[str],
                timeout_s: float = DEFAULT_TIMEOUT_S, flag_node: str | None = None,
                checksum_node: str | None = None,
                stop_nodes: list[str] | None = None,
                share_nodes: dict[str, str] | None = None) -> list[tuple[str, str]]:
    """Hand the tables over (``nodes[i]`` gets ``sampled.tables[i]``, the stop tables go
    to the nodes :func:`stop_table_nodes` gives; the share settings to the nodes
    :func:`share_nodes` gives, ``share_nodes`` naming some by the block's output name;
    the flag and checksum nodes as :func:`handover_nodes` gives them; see the module doc
    for the steps); return the (:func:`table_labels`, node) pairs written, then the
    (share setting's name, node) pairs. Raises InputError for bad arguments and
    :class:`PushError` when the server cannot be reached, refuses a node or a step fails."""
    main_thread = threading.current_thread() is threading.main_thread()
    saved = {}
    if main_thread:
        saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return asyncio.run(_run(sampled, endpoint, nodes, timeout_s, flag_node,
                                checksum_node, main_thread, stop_nodes, share_nodes))
    finally:
        # asyncio resets a handler it took to the default: give back the caller's
        for sig, handler in saved.items():
            with contextlib.suppress(Exception):
                if handler is not None:
                    signal.signal(sig, handler)
