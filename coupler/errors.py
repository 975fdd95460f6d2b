"""Errors a user can act on. The CLI prints them as one paragraph and exits with 2."""


class UserError(Exception):
    """Base of every error caused by input or environment, not by a bug."""

    exit_code = 2


class CaseError(UserError):
    """A case file is wrong: names the file, the key, the value and what is allowed."""

    def __init__(self, path, key, value, allowed, why=""):
        self.path, self.key, self.value, self.allowed = str(path), key, value, allowed
        what = f"has {why}" if why else f"= {value!r} is not allowed"
        super().__init__(f"{self.path}: key '{key}' {what}. Allowed: {allowed}.")


class EngineError(UserError):
    """An engine is missing or failed; carries the tail of its log and the failing input."""

    def __init__(self, engine, message, input_path=None, log_tail=""):
        self.engine, self.input_path, self.log_tail = engine, input_path, log_tail
        text = f"{engine}: {message}"
        if input_path:
            text += f" Failing input: {input_path}."
        if log_tail:
            text += "\n--- last lines of the log ---\n" + log_tail.rstrip()
        super().__init__(text)


class StabilityError(UserError):
    """The coupled run left its safe range (lost particles, diverging iteration)."""


class MeshError(UserError):
    """A mesh LIGGGHTS would silently alter (degenerate, duplicate, outside the box)."""
