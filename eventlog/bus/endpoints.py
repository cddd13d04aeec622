"""The syntax of a zenoh endpoint, checked before a session is configured: a plain one-line error, not zenoh's."""

from __future__ import annotations

import ipaddress
import re
import socket

from eventlog.errors import EventlogError

FORM = "<protocol>/<address>[?<metadata>][#<config>], e.g. tcp/127.0.0.1:7447"
HOST_PORT = ("tcp", "udp", "tls", "quic", "ws")
"""The protocols whose address is ``host:port``."""
OTHER = ("unixsock-stream", "unixpipe", "serial", "vsock")
_LABEL = re.compile(r"[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?")


def check_endpoint(option: str, endpoint: str) -> None:
    """Refuse an endpoint zenoh would not parse, or whose host or port cannot exist, naming ``option``."""
    protocol, slash, rest = endpoint.partition("/")
    address = re.split(r"[?#]", rest, maxsplit=1)[0]
    if not slash or not protocol or not address:
        raise EventlogError(f"{option} {endpoint!r}: an endpoint is {FORM}")
    if protocol not in HOST_PORT + OTHER:
        raise EventlogError(f"{option} {endpoint}: unknown protocol {protocol!r} "
                            f"(one of {', '.join(HOST_PORT + OTHER)})")
    if protocol in HOST_PORT:
        problem = _host_port_problem(address, lowest_port=0 if option == "--listen" else 1)
        if problem:
            raise EventlogError(f"{option} {endpoint}: {problem}")


def _host_port_problem(address: str, lowest_port: int) -> str | None:
    host, colon, port = address.rpartition(":")
    if not colon or not host:
        return f"the address {address!r} is not host:port"
    if not port.isdigit() or not lowest_port <= int(port) <= 65535:
        return f"the port {port!r} is not a number in {lowest_port}..65535"
    if host.startswith("["):
        return _ip_problem(host[1:-1] if host.endswith("]") else host, 6)
    if re.fullmatch(r"[0-9.]+", host):
        return _ip_problem(host, 4)
    if len(host) > 253 or not all(_LABEL.fullmatch(label) for label in host.split(".")):
        return f"{host!r} is not a host name nor an IP address"
    return None


def _ip_problem(host: str, version: int) -> str | None:
    try:
        (ipaddress.IPv4Address if version == 4 else ipaddress.IPv6Address)(host)
    except ValueError:
        return f"{host!r} is not an IPv{version} address"
    return None


def check_listen_address(endpoint: str) -> None:
    """Refuse a ``--listen`` endpoint whose host is not an address of this machine (zenoh could not bind it)."""
    protocol, _, rest = endpoint.partition("/")
    if protocol not in HOST_PORT:
        return
    host = re.split(r"[?#]", rest, maxsplit=1)[0].rpartition(":")[0].strip("[]")
    try:
        addresses = {str(info[4][0]) for info in socket.getaddrinfo(host, 0, type=socket.SOCK_STREAM)}
    except (OSError, UnicodeError):
        raise EventlogError(f"--listen {endpoint}: cannot resolve the host {host!r}") from None
    for address in addresses:
        family = socket.AF_INET6 if ":" in address else socket.AF_INET
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            try:
                probe.bind((address, 0))  # any free port: only whether the address is this machine's
            except OSError as e:
                raise EventlogError(f"--listen {endpoint}: {address} is not an address of this machine "
                                    f"({e.strerror or e})") from None


def url_host(host: str) -> str:
    """``host`` as it goes into a URL: an IPv6 address in brackets (``ws://[::1]:8765``)."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def resolve_ip(option: str, host: str) -> str:
    """The IP address a host name or address binds to (servers that take an IP only), or a one-line error."""
    try:
        return str(socket.getaddrinfo(host.strip("[]"), None, type=socket.SOCK_STREAM)[0][4][0])
    except (socket.gaierror, UnicodeError) as e:
        raise EventlogError(f"{option} {host}: not an address of a host ({getattr(e, 'strerror', None) or e})"
                            ) from None
