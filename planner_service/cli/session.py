"""The LLM adapter of one command: built from flags and TESSERA_LLM_*, closed after use, and with
--record, every exchange saved as a cassette."""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path

import prompts
from planner_service.domain.world import World
from planner_service.errors import AdapterConfigError
from planner_service.interpret.llm import ADAPTERS, aclose, make_model
from planner_service.interpret.llm.settings import DEFAULT_BASE_URLS

from .options import llm_settings, world

__all__ = ["AdapterSession", "with_mission_adapter"]


class AdapterSession:
    def __init__(self, args: argparse.Namespace):
        self.adapter = args.adapter
        if self.adapter not in ADAPTERS:  # argparse checks --adapter, not a TESSERA_ADAPTER default
            raise AdapterConfigError(f"unknown adapter {self.adapter!r}; available: {', '.join(ADAPTERS)}")
        self.llm = llm_settings(args)
        self.recorder = None
        if self.llm.record_dir is not None:
            if self.adapter not in ("openai", "ollama"):
                raise AdapterConfigError("--record saves what an openai or ollama server answers; "
                                         f"the {self.adapter} adapter has no server")
            from planner_service.interpret.llm.recording import RecordingTransport  # httpx: only to record

            secret = self.llm.api_key.get_secret_value() if self.llm.api_key else None
            self.recorder = RecordingTransport(secret=secret)
        self.model = make_model(self.adapter, self.llm, transport=self.recorder)

    @property
    def base_url(self) -> str:
        """The server this session talks to ("" for the offline and replay adapters)."""
        if self.llm.base_url:
            return self.llm.base_url
        return DEFAULT_BASE_URLS[self.adapter] if self.adapter in ("openai", "ollama") else ""

    def run(self, work):
        async def go():
            try:
                return await work(self.model)
            finally:
                await aclose(self.model)
        return asyncio.run(go())

    def run_mission(self, mission: str, world: World, work):
        """`run`, then save what was recorded under a name made from the mission and the world."""
        try:
            return self.run(work)
        finally:
            if self.recorder is not None:  # the cassettes' module only to record: not on every plan's start
                from planner_service.interpret.llm.cassette import cassette_name

                self.save(cassette_name(mission, suffix=world.model_dump_json()), mission)

    def save(self, name: str, mission: str) -> Path | None:
        """Write what was recorded since the last save to DIR/name; None if nothing was."""
        if self.recorder is None:
            return None
        interactions = self.recorder.take()
        if not interactions:
            return None
        from planner_service.interpret.llm.cassette import Cassette

        cassette = Cassette(provider=self.adapter, base_url=self.llm.base_url or DEFAULT_BASE_URLS[self.adapter],
                            model=self.llm.model or "", prompt_version=prompts.PROMPT_VERSION, mission=mission,
                            interactions=interactions)
        path = cassette.save(self.llm.record_dir / name)
        print(f"recorded {len(interactions)} exchange{'s' if len(interactions) != 1 else ''} in {path}", file=sys.stderr)
        return path


def with_mission_adapter(args: argparse.Namespace, work):
    """`work(model, world, max_repairs)` for the command's MISSION, with the adapter and world its
    flags name; what an LLM server answered is saved with --record."""
    the_world = world(args)
    session = AdapterSession(args)
    return session.run_mission(args.mission, the_world,
                               lambda model: work(model, the_world, session.llm.max_repairs))
