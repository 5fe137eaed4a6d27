"""Agents that act in closed loop: the interface, the registry and the built-in agents."""

from robosr.agents.base import AGENTS, Agent, AgentConfig, Observation, build_agent

__all__ = ["AGENTS", "Agent", "AgentConfig", "Observation", "build_agent"]
