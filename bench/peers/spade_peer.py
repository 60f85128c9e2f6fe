"""SPADE peer: two agents, one per process, talking through SPADE's built-in
XMPP server (pyjabber), which runs embedded in process A as with
spade.run(..., embedded_xmpp_server=True) -- but started by hand, because that
helper binds fixed ports and the LAN address.  Every message goes
agent A -> server -> agent B (and back) over XMPP client connections.
"""

import asyncio
import sys
from concurrent.futures import ThreadPoolExecutor

import attrs
import loguru
import pyjabber.server
import spade
from _common import HOST, BenchError, Child, Responder, drive, free_port, main, signal_ready
from pyjabber import AppConfig
from pyjabber.server import Server
from pyjabber.server_parameters import Parameters
from spade.agent import Agent
from spade.behaviour import CyclicBehaviour, OneShotBehaviour
from spade.message import Message

# An IPv4-literal XMPP domain: slixmpp then connects to it directly, no DNS.
A_JID, B_JID, PASSWORD = f"a@{HOST}", f"b@{HOST}", "bench"
TIMEOUT_S = 20.0


def xmpp_server(client_port: int) -> Server:
    # pyjabber listens on [host, <LAN address>], the LAN address coming from
    # setup_query_local_ip(); returning None makes it listen on host only.
    pyjabber.server.setup_query_local_ip = lambda: None
    # Otherwise the defaults, as spade.run's embedded server uses.  The HTTP
    # upload plugin cannot be dropped (pyjabber's PluginManager always needs
    # it), so its web server also runs, on <host>:9090 = 127.0.0.1:9090; if
    # that port is taken pyjabber only logs an error.
    server = Server(
        Parameters(
            host=HOST,
            client_port=client_port,
            server_port=free_port(),  # s2s listener: unused, but kept off 5269
            database_in_memory=True,
        )
    )
    # pyjabber hashes passwords (at register/login only, never per message) in
    # a process pool whose forked workers outlive A if A is killed.  A thread
    # pool does the same job (pbkdf2_hmac releases the GIL) and dies with A.
    AppConfig.app_config = attrs.evolve(AppConfig.app_config, process_pool_exe=ThreadPoolExecutor(2))
    return server


def run_spade(coro_fn):
    """spade.run() logs and swallows exceptions; carry the outcome out."""
    outcome = {}

    async def wrapper():
        try:
            outcome["result"] = await coro_fn()
        except BaseException as e:  # noqa: BLE001 - re-raised below
            outcome["error"] = e

    spade.run(wrapper())
    if "error" in outcome:
        raise outcome["error"]
    return outcome.get("result")


class Drive(OneShotBehaviour):
    def __init__(self, counts: dict, child: Child):
        super().__init__()
        self.counts, self.child, self.result, self.error = counts, child, None, None

    async def run(self):
        async def send(msg: str) -> None:
            await self.send(Message(to=B_JID, body=msg))

        async def recv(timeout: float):
            msg = await self.receive(timeout=timeout)
            return None if msg is None else msg.body

        try:
            self.result = await drive(send, recv, self.counts, self.child)
        except Exception as e:  # noqa: BLE001 - handed to parent()
            self.error = e


class Echo(CyclicBehaviour):
    def __init__(self, flood: int):
        super().__init__()
        self.responder = Responder(flood)

    async def run(self):
        msg = await self.receive(timeout=10)
        if msg is not None:
            reply = self.responder.on_message(msg.body)
            if reply is not None:
                await self.send(Message(to=A_JID, body=reply))


async def parent(counts: dict, budget: float) -> dict:
    loguru.logger.remove()  # pyjabber logs every connection at INFO
    loguru.logger.add(sys.stderr, level="WARNING")
    port = free_port()
    server = xmpp_server(port)
    server_task = asyncio.create_task(server.start())
    agent = None
    try:
        await asyncio.wait_for(server.ready.wait(), TIMEOUT_S)
        agent = Agent(A_JID, PASSWORD, port=port)
        await asyncio.wait_for(agent.start(auto_register=True), TIMEOUT_S)
        with Child(__file__, port, counts["flood"], budget) as child:
            await child.wait_ready()
            behaviour = Drive(counts, child)
            agent.add_behaviour(behaviour)
            await behaviour.join(budget)
            if behaviour.error is not None:
                raise behaviour.error
            return behaviour.result
    except (TimeoutError, OSError) as e:
        raise BenchError(f"SPADE setup or run failed: {e!r}") from e
    finally:
        if agent is not None:
            await asyncio.wait_for(agent.stop(), 5)
        server_task.cancel()
        await asyncio.gather(server_task, return_exceptions=True)
        AppConfig.app_config.process_pool_exe.shutdown(wait=False, cancel_futures=True)


async def child(port: int, flood: int) -> None:
    agent = Agent(B_JID, PASSWORD, port=port)
    await asyncio.wait_for(agent.start(auto_register=True), TIMEOUT_S)
    agent.add_behaviour(Echo(flood))
    signal_ready()
    await asyncio.Event().wait()  # serve until A kills us


if __name__ == "__main__":
    main(
        "spade",
        lambda args, counts, budget: run_spade(lambda: parent(counts, budget)),
        lambda args: run_spade(lambda: child(args.port, args.flood)),
    )
