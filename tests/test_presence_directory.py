"""Presence (AMS) and the directory (DF), on an in-process bus."""

from __future__ import annotations

from agents import Agent, PresenceEvent


async def test_presence_lists_and_watches_agents(bus, run_id):
    async with Agent("observer", run_id).started(bus) as observer:
        assert await observer.presence.agents() == {"observer"}
        async with observer.presence.watch() as events:
            assert await events.next(timeout=5) == PresenceEvent("observer", True)
            async with Agent("visitor", run_id).started(bus):
                assert await events.next(timeout=5) == PresenceEvent("visitor", True)
                assert await observer.presence.agents() == {"observer", "visitor"}
            assert await events.next(timeout=5) == PresenceEvent("visitor", False)
        await observer.presence.wait_gone("visitor", timeout=5)


async def test_wait_for_names_who_never_came(bus, run_id):
    async with Agent("observer", run_id).started(bus) as observer:
        try:
            await observer.presence.wait_for("observer", "ghost", timeout=0.2)
        except TimeoutError as exc:
            assert "['ghost'] never appeared" in str(exc)
        else:
            raise AssertionError("wait_for returned for an agent that does not exist")


async def test_directory_register_search_and_watch(bus, run_id):
    async with Agent("a", run_id).started(bus) as a, Agent("b", run_id).started(bus) as b:
        async with a.directory.watch("transport") as events:
            b.directory.register("transport", "truck", capacity=10, zone="north")
            b.directory.register("transport", "van", capacity=2, zone="north")
            b.directory.register("weather", "forecast")
            seen = {(await events.next(timeout=5)).service.name for _ in range(2)}
            assert seen == {"truck", "van"}

            found = await a.directory.search("transport")
            assert [(s.name, s.provider, s.properties["capacity"]) for s in found] == [
                ("truck", "b", 10), ("van", "b", 2)]
            assert [s.name for s in await a.directory.search("transport", capacity=2)] == ["van"]
            assert [s.type for s in await a.directory.search()] == ["transport", "transport", "weather"]
            assert await a.directory.search("transport", provider="a") == []

            b.directory.deregister("transport", "van")
            event = await events.next(timeout=5)
            assert (event.kind, event.service.name, event.service.properties) == (
                "deregistered", "van", {"capacity": 2, "zone": "north"})
        b_services = b.directory.registered
        assert {s.name for s in b_services} == {"truck", "forecast"}
    # b is gone: so are its services
    async with Agent("c", run_id).started(bus) as c:
        assert await c.directory.search() == []
