"""Bring your own outputs: ``bench export|import`` (closed loop, in rounds) and ``data export-prompts|score-responses``.

These commands let users evaluate models they can only reach through a hosted
batch API or a separate generation job: robosr writes the requests, the user
generates, robosr scores (:mod:`robosr.bench.batch`, :mod:`robosr.data.offline`).
They join the ``bench`` and ``data`` groups that their own modules register.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from robosr.cli.runconfig import run_config_option


def _group(app: typer.Typer, name: str) -> typer.Typer | None:
    for info in app.registered_groups:
        if info.name == name and info.typer_instance is not None:
            return info.typer_instance
    return None


def _plots(plots: bool) -> bool:
    from robosr.cli.bench import plots_available

    return plots_available(plots)


def _report(rep: Any) -> None:
    from robosr.bench.report import table_document

    if rep.done:
        typer.echo(table_document([rep.summary]))
        typer.echo(f"all {rep.total} episodes ended after round {rep.round}")
        return
    typer.echo(f"round {rep.round}: {len(rep.requests)} open episode(s), {rep.finished}/{rep.total} ended"
               + (f", {rep.new_replies} new replies" if rep.new_replies else ""))
    typer.echo(f"wrote {rep.requests_path} (OpenAI Batch API input lines); generate one reply per line and run "
               f"'robosr bench import {rep.requests_path.parent} REPLIES.jsonl'")


def bench_export(
    agent: Annotated[str, typer.Option("--agent", "-a", help="an agent whose model calls go through complete(messages): llm, or a plug-in")],
    out: Annotated[Path, typer.Option("--out", "-o", help="batch run folder (resumed if it holds this run)")],
    configs: Annotated[Optional[Path], typer.Option("--configs", help="saved_configs.yaml (default: bundled sample)")] = None,  # noqa: UP045
    generate: Annotated[Optional[int], typer.Option("--generate", help="procedural suites: N tasks per cell")] = None,  # noqa: UP045
    mode: Annotated[str, typer.Option("--mode", help="reference | feedback | perturb")] = "reference",
    profile: Annotated[Optional[str], typer.Option("--profile", help="semantics: gsr | robosr (reference mode is always gsr; the other modes default to robosr)")] = None,  # noqa: UP045
    seed: Annotated[int, typer.Option("--seed", help="episode seed (perturbations; task generation)")] = 0,
    max_steps: Annotated[Optional[int], typer.Option("--max-steps", help="step budget (default per mode: 14/20/28)")] = None,  # noqa: UP045
    instructions: Annotated[Optional[Path], typer.Option("--instructions", help="JSON: config number -> instruction shown")] = None,  # noqa: UP045
    agent_option: Annotated[Optional[list[str]], typer.Option("--agent-option", "-O", help="agent option key=value (repeatable)")] = None,  # noqa: UP045
    perturb_p: Annotated[float, typer.Option("--perturb-p", help="perturbation probability per turn")] = 0.3,
    run_config: Annotated[Optional[Path], run_config_option()] = None,  # noqa: UP045
) -> None:
    """Start (or resume) a closed-loop run through a batch API: write every open episode's next request."""
    from robosr.bench.batch import start_batch
    from robosr.cli.bench import coerce_options, select_tasks

    tasks, shown = select_tasks(configs, generate, seed, instructions)
    rep = start_batch(tasks, agent, coerce_options(agent, agent_option or []), out_dir=out, mode=mode, seed=seed,
                      max_steps=max_steps, instructions=shown, perturb_probability=perturb_p, plots=_plots(True),
                      profile=profile)
    _report(rep)


def bench_import(
    folder: Annotated[Path, typer.Argument(help="batch run folder made by 'robosr bench export'")],
    replies: Annotated[list[Path], typer.Argument(help="JSONL replies: {custom_id, reply} or OpenAI Batch API output")],
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="write PNG plots at the end (needs matplotlib)")] = True,
) -> None:
    """Apply replies to the pending requests, advance every open episode, write the next round (or the table)."""
    from robosr.bench.batch import import_replies

    _report(import_replies(folder, replies, plots=_plots(plots)))


def export_prompts_cmd(
    directory: Annotated[Path, typer.Argument(help="a dataset built by 'robosr data build'")],
    out: Annotated[Path, typer.Option("--out", "-o", help="requests JSONL to write (OpenAI Batch API input lines)")],
    type_: Annotated[Optional[list[str]], typer.Option("--type", help="task type (repeatable; default: goal_interp, forward, inverse, next_action)")] = None,  # noqa: UP045
    split: Annotated[Optional[str], typer.Option("--split", help="train | validation | test (default: all)")] = "test",  # noqa: UP045
    limit: Annotated[Optional[int], typer.Option("--limit", help="at most N samples")] = None,  # noqa: UP045
    model: Annotated[str, typer.Option("--model", help="model name written into each request body")] = "model",
    temperature: Annotated[float, typer.Option(help="sampling temperature written into each request")] = 0.0,
    max_tokens: Annotated[int, typer.Option(help="max_tokens written into each request")] = 512,
) -> None:
    """Write the prompt of every selected single-step sample as a batch request (custom_id = sample_id)."""
    from robosr.data.offline import SINGLE_STEP, export_prompts

    n = export_prompts(directory, out, types=tuple(type_ or SINGLE_STEP), split=split or None, limit=limit,
                       body={"model": model, "temperature": temperature, "max_tokens": max_tokens})
    typer.echo(f"wrote {n} requests to {out}")


def score_responses_cmd(
    directory: Annotated[Path, typer.Argument(help="the dataset the prompts came from")],
    prompts: Annotated[Path, typer.Option("--prompts", help="the requests file written by export-prompts")],
    responses: Annotated[Path, typer.Option("--responses", help="JSONL: {custom_id, reply} or OpenAI Batch API output")],
    out: Annotated[Optional[Path], typer.Option("--out", "-o", help="also write the scores as JSON")] = None,  # noqa: UP045
    show: Annotated[int, typer.Option(help="wrong answers to print")] = 5,
) -> None:
    """Score responses with the data engine's own checks (valid = the label checks pass; exact = the reference)."""
    import json

    from robosr.data.offline import score_responses, scores_table
    from robosr.fsio import atomic_write_json

    scores = score_responses(directory, prompts, responses)
    typer.echo(scores_table(scores))
    for w in scores["wrong"][:show]:
        typer.echo(f"WRONG {w['sample_id']} [{w['task_type']}] {w['problem']}: {w['detail']}")
    if out is not None:
        atomic_write_json(out, scores)
        typer.echo(f"wrote {out}")
    else:
        typer.echo(json.dumps(scores["overall"]))


def register(app: typer.Typer) -> None:
    bench = _group(app, "bench")
    if bench is not None:
        bench.command("export")(bench_export)
        bench.command("import")(bench_import)
    data = _group(app, "data")
    if data is not None:
        data.command("export-prompts")(export_prompts_cmd)
        data.command("score-responses")(score_responses_cmd)
