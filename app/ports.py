"""Whether a local port can be bound, asked before a server starts so that its message can name
the option that chose the port (viser would take the next port; asyncio says only "address
already in use")."""

from __future__ import annotations

import socket

__all__ = ["port_is_free"]


def port_is_free(host: str, port: int) -> bool:
    """Whether `host:port` can be bound now (as viser's server will: address reuse on)."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror:
        return True  # let viser report the bad host
    for family, kind, proto, _, address in infos[:1]:
        with socket.socket(family, kind, proto) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind(address)
            except OSError:
                return False
    return True
