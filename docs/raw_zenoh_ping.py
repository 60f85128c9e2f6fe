#!/usr/bin/env python3
"""Talk to a Robotopia agent with nothing but the `zenoh` package and `json`.

    python docs/raw_zenoh_ping.py --connect tcp/127.0.0.1:7447 --run-id demo --agent ping

Sends `query-ref "ping"` to the agent's inbox and prints its reply (one JSON
object) on stdout; exits 1 if no reply comes within --timeout seconds.
This file imports no Robotopia code on purpose: it is the proof that the wire
format in docs/wire.md is all another program needs.
"""

import argparse
import json
import queue
import sys
import time
import uuid

import zenoh


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", required=True, help="router endpoint, e.g. tcp/127.0.0.1:7447")
    parser.add_argument("--run-id", required=True)
    parser.add_argument("--agent", default="ping")
    parser.add_argument("--name", default=f"raw-{uuid.uuid4().hex[:8]}", help="our own agent name")
    parser.add_argument("--timeout", type=float, default=10.0)
    args = parser.parse_args()

    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([args.connect]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    prefix = f"robotopia/{args.run_id}"
    replies: queue.Queue[bytes] = queue.Queue()
    # Our inbox, then our presence: once others see us, our inbox is known to the bus.
    inbox = session.declare_subscriber(f"{prefix}/acl/{args.name}",
                                       lambda sample: replies.put(sample.payload.to_bytes()))
    presence = session.liveliness().declare_token(f"{prefix}/presence/{args.name}")
    try:
        # Wait (bounded) until the agent is alive.
        deadline = time.monotonic() + args.timeout
        while time.monotonic() < deadline:
            alive = [str(r.ok.key_expr) for r in session.liveliness().get(f"{prefix}/presence/{args.agent}",
                                                                           timeout=1.0) if r.ok]
            if alive:
                break
        else:
            print(f"agent {args.agent!r} is not alive in run {args.run_id!r}", file=sys.stderr)
            return 1
        conversation = uuid.uuid4().hex
        session.put(f"{prefix}/acl/{args.agent}", json.dumps({
            "performative": "query-ref", "sender": args.name, "receivers": [args.agent],
            "content": "ping", "conversation_id": conversation, "reply_with": "ping-1",
        }))
        while (left := deadline - time.monotonic()) > 0:
            try:
                payload = replies.get(timeout=left)
            except queue.Empty:
                break
            reply = json.loads(payload)
            for message in reply if isinstance(reply, list) else [reply]:
                if message.get("conversation_id") == conversation:
                    print(json.dumps(message))
                    return 0
        print(f"no reply from {args.agent!r} within {args.timeout} s", file=sys.stderr)
        return 1
    finally:
        presence.undeclare()  # gone from the run first, then deaf
        inbox.undeclare()
        session.close()


if __name__ == "__main__":
    sys.exit(main())
