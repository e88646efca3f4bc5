"""The paper's experiments and the real-data protocol, run on the project's libraries."""
