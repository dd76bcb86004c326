"""Error types of plancc. Each kind of bad input has its own exception type;
the CLI catches PlanccError once and prints it as one line (docs/cli.md lists
the exit codes)."""

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3  # plancc compile: no plan reaches the goal
EXIT_DEVICE = 4  # plancc flash: the device is missing, silent, or refused the plan
EXIT_CLUSTER = 5  # --scheduler: no Dask scheduler answers at that address


class PlanccError(Exception):
    """Base class; `exit_code` is what the CLI returns."""

    exit_code = EXIT_INTERNAL


class InputError(PlanccError):
    """A file or an argument the user gave is unusable.

    The message names the file, the place in it and the problem, e.g.
    ``parts/x.json: vertices[3][0]: not a finite number``.
    """

    exit_code = EXIT_BAD_INPUT

    def __init__(self, source: str, place: str, problem: str):
        self.source = source
        self.place = place
        self.problem = problem
        where = f"{source}: {place}" if place else source
        super().__init__(f"{where}: {problem}")


class PartError(InputError):
    """The part file is malformed or describes an impossible part."""


class RigError(InputError):
    """The rig file is malformed or its limits are impossible."""


class ArgumentError(InputError):
    """A command-line argument is unusable."""

    @classmethod
    def cannot_write(cls, path, e: OSError) -> "ArgumentError":
        """The one "cannot write" error: an output file given on the command line."""
        return cls(str(path), "", f"cannot write: {e.strerror or e}")


class PlanError(InputError):
    """The plan file (plan.bin, docs/plan-format.md) is unreadable or invalid."""


class UnreachableGoal(PlanccError):
    """No plan reaches the goal; the message says why. Exit code 3."""

    exit_code = EXIT_UNREACHABLE


class ClusterError(PlanccError):
    """The Dask scheduler given with --scheduler cannot be reached. Exit code 5."""

    exit_code = EXIT_CLUSTER


class DeviceError(PlanccError):
    """The device (serial port, firmware) failed: a port that cannot be
    opened, a device that does not answer, a plan the firmware refused.

    The message names the port and the problem, e.g.
    ``/dev/ttyACM0: the device refused the plan: error:42 plan: omega above
    the firmware's top speed``. Exit code 4 (EXIT_DEVICE).
    """

    exit_code = EXIT_DEVICE

    def __init__(self, port: str, problem: str, code: int | None = None):
        self.port = port
        self.problem = problem
        self.code = code  # the firmware's error code, when it gave one
        super().__init__(f"{port}: {problem}")
