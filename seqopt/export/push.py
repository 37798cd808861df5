"""Pushing the tables to a controller over OPC UA (asyncua client).

Each exported drive's table goes to one node, in order: the first ``--node`` receives the
first drive's table (the schedule's order, or the order given with ``--drives``). A node
must be a writable array of Float (IEC REAL); a plain list of Python floats would go out
as Double, which a REAL node refuses, so the values are sent as a Float variant.

Before anything is written every node is read: it must exist, hold Float, be an array,
and (unless still empty) hold as many values as the table. Only then are all tables
written in one Write request, so a wrong node id or type leaves the controller untouched.
Connection problems and refusals are one-line :class:`PushError` / ``InputError``.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
from urllib.parse import urlparse

from seqopt.errors import InputError, SeqoptError
from seqopt.export.tables import SampledSchedule

DEFAULT_TIMEOUT_S = 5.0
MAX_TIMEOUT_S = 600.0
"""Longest connection and request timeout, s (asyncio cannot wait for an infinite one)."""


class PushError(SeqoptError):
    """The controller could not be reached or refused the tables."""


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


def _parse_nodes(nodes: list[str], sampled: SampledSchedule):
    """The node ids, one per exported drive, as asyncua NodeIds."""
    from asyncua import ua

    names = [t.name for t in sampled.tables]
    if len(nodes) != len(names):
        raise InputError("", "--node", f"{len(nodes)} node(s) for {len(names)} drive(s) "
                                       f"({', '.join(names)}): give one --node per drive, in "
                                       f"that order")
    out = []
    for text in nodes:
        try:
            out.append(ua.NodeId.from_string(text))
        except (ValueError, TypeError, ua.UaError):
            raise InputError(text, "--node", "not an OPC UA node id (e.g. ns=2;s=Name or "
                                             "ns=4;i=1001)") from None
    return out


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


async def _check_node(node, text: str, n_values: int) -> None:
    """Refuse a node that is missing, not Float, not an array, or of another length."""
    from asyncua import ua

    try:
        dtype = await node.read_data_type()
        value = await node.read_value()
    except ua.UaStatusCodeError as exc:
        raise PushError(f"node {text}: {type(exc).__name__} (does the node exist?)") from None
    if (dtype.NamespaceIndex, dtype.Identifier) != (0, ua.ObjectIds.Float):
        try:
            kind = (await node.read_data_type_as_variant_type()).name
        except (ua.UaError, ValueError, KeyError):
            kind = dtype.to_string()
        raise PushError(f"node {text}: BadTypeMismatch, the node holds {kind}; the tables are "
                        f"Float (IEC REAL) arrays")
    if not isinstance(value, list):
        raise PushError(f"node {text}: holds a single value, not an array of {n_values} REALs")
    if value and len(value) != n_values:
        raise PushError(f"node {text}: holds {len(value)} values, the table has {n_values} "
                        f"(export with the step the PLC array was sized for)")


async def _push(sampled: SampledSchedule, endpoint: str, node_ids, texts, timeout_s: float):
    """Connect, check every node, write every table, disconnect."""
    from asyncua import Client, ua

    client = Client(endpoint, timeout=timeout_s)
    try:
        await asyncio.wait_for(client.connect(), timeout_s)
    except (OSError, asyncio.TimeoutError, ua.UaError) as exc:
        with contextlib.suppress(Exception):
            client.disconnect_socket()
        raise PushError(f"{endpoint}: cannot connect: {_connect_reason(exc, timeout_s)}") from None
    try:
        nodes = [client.get_node(nid) for nid in node_ids]
        for node, text, table in zip(nodes, texts, sampled.tables):
            await _check_node(node, text, len(table.values))
        values = [ua.DataValue(ua.Variant([float(v) for v in t.values], ua.VariantType.Float))
                  for t in sampled.tables]
        statuses = await client.write_values(nodes, values, raise_on_partial_error=False)
        for text, status in zip(texts, statuses):
            if not status.is_good():
                raise PushError(f"node {text}: write refused ({status.name})")
    except (OSError, asyncio.TimeoutError) as exc:
        raise PushError(f"{endpoint}: connection lost: {_connect_reason(exc, timeout_s)}") from None
    finally:
        with contextlib.suppress(Exception):
            await client.disconnect()
    return list(zip([t.name for t in sampled.tables], texts))


async def push_tables_async(sampled: SampledSchedule, endpoint: str, nodes: list[str],
                            timeout_s: float = DEFAULT_TIMEOUT_S) -> list[tuple[str, str]]:
    """:func:`push_tables` for callers already inside an event loop (e.g. a notebook)."""
    check_endpoint(endpoint)
    if not timeout_s > 0:
        raise InputError("", "--timeout", f"must be positive, got {timeout_s!r}")
    if not timeout_s <= MAX_TIMEOUT_S:
        raise InputError("", "--timeout", f"must be at most {MAX_TIMEOUT_S:g} s, got "
                                          f"{timeout_s!r}")
    node_ids = _parse_nodes(nodes, sampled)
    # asyncua logs session and security defaults; the user gets one line, not those
    log = logging.getLogger("asyncua")
    level = log.level
    log.setLevel(logging.CRITICAL)
    try:
        return await _push(sampled, endpoint, node_ids, nodes, timeout_s)
    finally:
        log.setLevel(level)


def push_tables(sampled: SampledSchedule, endpoint: str, nodes: list[str],
                timeout_s: float = DEFAULT_TIMEOUT_S) -> list[tuple[str, str]]:
    """Write each drive's table to its node (``nodes[i]`` gets ``sampled.tables[i]``);
    return the (drive, node) pairs written. Raises InputError for bad arguments and
    :class:`PushError` when the server cannot be reached or refuses a node."""
    return asyncio.run(push_tables_async(sampled, endpoint, nodes, timeout_s))
