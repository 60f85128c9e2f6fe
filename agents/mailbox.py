"""An agent's mailbox: messages wait here until a behaviour takes one that matches.

``get(template)`` returns the oldest queued message that matches, or waits on a
future (no polling) until one arrives. Messages nobody asked for stay queued,
in arrival order, for whoever asks later.
"""

from __future__ import annotations

import asyncio
from collections import deque

from agents.acl import Message
from agents.template import Template


class Mailbox:
    def __init__(self) -> None:
        self._messages: deque[Message] = deque()
        self._waiters: list[tuple[Template | None, asyncio.Future[Message]]] = []

    def __len__(self) -> int:
        return len(self._messages)

    def put(self, message: Message) -> None:
        """Give ``message`` to the first waiter whose template matches, else queue it."""
        if self._waiters:
            self._offer(message)
        else:
            self._messages.append(message)

    def take(self, template: Template | None = None) -> Message | None:
        """The oldest queued message matching ``template``, removed from the queue; or None."""
        messages = self._messages
        if not messages:
            return None
        if template is None:
            return messages.popleft()
        for i, message in enumerate(messages):
            if template.match(message):
                del messages[i]
                return message
        return None

    async def get(self, template: Template | None = None, timeout: float | None = None) -> Message | None:
        """Wait up to ``timeout`` seconds (forever if None) for a matching message."""
        message = self.take(template)
        if message is not None or timeout == 0:
            return message
        future: asyncio.Future[Message] = asyncio.get_running_loop().create_future()
        entry = (template, future)
        self._waiters.append(entry)
        try:
            async with asyncio.timeout(timeout):
                return await future
        except TimeoutError:
            # Delivered in the very instant the timeout fired: it is ours, not lost.
            return future.result() if future.done() and not future.cancelled() else None
        except asyncio.CancelledError:
            if future.done() and not future.cancelled():
                self._offer(future.result(), front=True)
            raise
        finally:
            if entry in self._waiters:
                self._waiters.remove(entry)

    def _offer(self, message: Message, front: bool = False) -> None:
        for i, (template, future) in enumerate(self._waiters):
            if not future.done() and (template is None or template.match(message)):
                del self._waiters[i]
                future.set_result(message)
                return
        if front:
            self._messages.appendleft(message)
        else:
            self._messages.append(message)
