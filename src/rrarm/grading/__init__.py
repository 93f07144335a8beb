"""The exercise as homework: a submission's parts checked against rrarm's model in a confined child process,
a class graded into a gradebook, and what GitHub Classroom and Gradescope read. Only the command line uses it."""

__all__ = []
