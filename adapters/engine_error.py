"""The one error an adapter raises: an engine is missing or failed. It carries the tail
of the engine's log and the input that failed; the CLI prints it as a user error."""


class EngineError(Exception):
    exit_code = 2

    def __init__(self, engine, message, input_path=None, log_tail=""):
        self.engine, self.input_path, self.log_tail = engine, input_path, log_tail
        text = f"{engine}: {message}"
        if input_path:
            text += f" Failing input: {input_path}."
        if log_tail:
            text += "\n--- last lines of the log ---\n" + log_tail.rstrip()
        super().__init__(text)
