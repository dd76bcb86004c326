"""Where a command's output goes: stdout or the file given with -o. Every
"cannot write" error is ArgumentError.cannot_write (exit code 2);
a closed pipe on stdout is not one (plancc.cli.main ends quietly, exit 141)."""

from __future__ import annotations

import sys

from plancc.errors import ArgumentError


cannot_write = ArgumentError.cannot_write


class Output:
    """`with Output(path) as out: out.write(text)`: stdout when path is None."""

    def __init__(self, path: str | None, mode: str = "w"):
        self.path = path
        self.mode = mode
        self.f = None

    def __enter__(self):
        if self.path is None:
            self.f = sys.stdout if "b" not in self.mode else sys.stdout.buffer
        else:
            try:
                if "b" in self.mode:
                    self.f = open(self.path, self.mode)
                else:
                    self.f = open(self.path, self.mode, encoding="utf-8", newline="\n")
            except OSError as e:
                raise cannot_write(self.path, e) from None
        return self

    def write(self, data) -> None:
        try:
            self.f.write(data)
        except BrokenPipeError:
            raise   # the reader went away: plancc.cli.main ends quietly (exit 141)
        except OSError as e:
            raise cannot_write(self.path or "stdout", e) from None

    def __exit__(self, *exc):
        if self.path is not None and self.f is not None:
            try:
                self.f.close()
            except OSError as e:
                if exc[0] is None:
                    raise cannot_write(self.path, e) from None
        return False


def write_file(path, data, mode: str = "w") -> None:
    """Write text (or bytes, mode 'wb') to the file at path."""
    with Output(str(path), mode) as out:
        out.write(data)
