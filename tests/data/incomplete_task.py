from app.task_api import Task


class Incomplete(Task):
    name = "incomplete"
    description = "Has no judge."

    def build_tree(self, ctx):
        return None
