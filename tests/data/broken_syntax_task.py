from app.task_api import Task


class Broken(Task):
    name = "broken"
    def build_tree(self, ctx)
        return None
