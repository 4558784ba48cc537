"""The one exception a user of jumper has to catch."""


class JumperError(ValueError):
    """Bad input or an unsolvable request, with a message naming the file, frame, column or value."""
