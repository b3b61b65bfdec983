#!/usr/bin/env python3
"""Runs the commands of every documentation page, as a reader would type them.

Each ```sh block of README.md and docs/*.md runs as one bash script (`set -euo pipefail`), in
a scratch folder that holds the repository's files (examples/, foxglove/, ...) and with the
release `haptic` first on the PATH; background jobs (`&`) are waited for at the block's end,
or killed after the time limit; whatever a block leaves running (a failed block's server) is
killed with it. A block marked ```sh no-run is not run (set-up commands CI
runs anyway, commands that serve until stopped, placeholders a reader fills in); every other
block must exit 0. Usage: doc_commands.py REPO_ROOT [PAGE ...]
"""
import os, pathlib, re, shutil, signal, subprocess, sys, tempfile, time

LIMIT_S = 600


def blocks(page):
    """(line, info, text) of every fenced block of `page`."""
    out, info, start, body = [], None, 0, []
    for k, line in enumerate(page.read_text().split("\n"), 1):
        if line.startswith("```"):
            if info is None:
                info, start, body = line[3:].strip(), k, []
            else:
                out.append((start, info, "\n".join(body)))
                info = None
        elif info is not None:
            body.append(line)
    if info is not None:
        sys.exit(f"{page}:{start}: a code block is not closed")
    return out


def main():
    root = pathlib.Path(sys.argv[1]).resolve()
    pages = [pathlib.Path(p).resolve() for p in sys.argv[2:]] or [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    haptic = root / "target" / "release" / "haptic"
    if not haptic.exists():
        sys.exit(f"{haptic}: build it first (cargo build --release -p haptic-cli)")
    bindir = pathlib.Path(tempfile.mkdtemp(prefix="doc-bin-"))
    (bindir / "haptic").symlink_to(haptic)
    env = dict(os.environ, PATH=f"{bindir}:{os.environ['PATH']}", CARGO_TARGET_DIR=str(root / "target"))
    failed, ran, skipped = [], 0, 0
    for page in pages:
        for line, info, text in blocks(page):
            words = info.split()
            if not words or words[0] not in ("sh", "bash", "console"):
                continue
            where = f"{page.relative_to(root) if page.is_relative_to(root) else page}:{line}"
            if "no-run" in words[1:]:
                skipped += 1
                continue
            scratch = pathlib.Path(tempfile.mkdtemp(prefix="doc-"))
            for entry in root.iterdir():
                if entry.name not in (".git",):
                    (scratch / entry.name).symlink_to(entry)
            script = "set -euo pipefail\n" + text + "\nwait\n"
            t0 = time.monotonic()
            # output to files, not pipes: a background job left behind by a failed block must
            # not hold the block open; the block's whole process group is killed at its end
            with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
                shell = subprocess.Popen(["bash", "-c", script], cwd=scratch, env=env, stdout=out,
                                         stderr=err, start_new_session=True)
                try:
                    status = shell.wait(timeout=LIMIT_S)
                except subprocess.TimeoutExpired:
                    status = "timeout"
                try:
                    os.killpg(shell.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                shell.wait()
                err.seek(0)
                said = err.read().decode(errors="replace")
            elapsed = time.monotonic() - t0
            ran += 1
            if status == 0:
                print(f"ok    {where} ({elapsed:.1f} s)")
            else:
                print(f"FAIL  {where}: exit {status} after {elapsed:.1f} s\n{said.strip()[-2000:]}")
                failed.append(where)
            shutil.rmtree(scratch, ignore_errors=True)
    shutil.rmtree(bindir, ignore_errors=True)
    print(f"{ran} blocks run, {skipped} marked no-run, {len(failed)} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
