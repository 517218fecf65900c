"""Session tab: open, save, save-as (names confined to the sessions folder), autosave recovery."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..session import SESSION_FIELDS, Session

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext


class SessionPanel:
    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.folder_md = gui.add_markdown(f"Sessions folder: `{ctx.store.folder}`")
        self.name = gui.add_text("Session name", initial_value="untitled")
        self.save_btn = gui.add_button("Save", icon=None)
        self.save_as_name = gui.add_text("Save as file", initial_value="my-session.json")
        self.save_as_btn = gui.add_button("Save as")
        files = tuple(ctx.store.list()) or ("(none)",)
        self.files = gui.add_dropdown("Open file", files, initial_value=files[0])
        self.others_md = gui.add_markdown("")
        self.refresh_btn = gui.add_button("Refresh list")
        self.open_btn = gui.add_button("Open")
        self.recover_btn = gui.add_button("Recover autosave", visible=False)
        self.msg = gui.add_markdown("")
        self.name.on_update(self._on_name)
        self.save_btn.on_click(lambda _: self.save())
        self.save_as_btn.on_click(lambda _: self.save_as(self.save_as_name.value))
        self.open_btn.on_click(lambda _: self.open(self.files.value))
        self.refresh_btn.on_click(lambda _: self.refresh())
        self.recover_btn.on_click(lambda _: self.recover())
        ctx.on_session(self._on_session)

    def _on_session(self, session: Session, changed: frozenset) -> None:
        if changed == SESSION_FIELDS:
            self.load(session)

    def load(self, session: Session) -> None:
        self.name.value = session.name
        if self.ctx.store.current is not None:
            self.save_as_name.value = self.ctx.store.current.name
        self.refresh()
        warn = "".join(f"\n- {w}" for w in self.ctx.store.warnings)
        self.msg.content = f"Warnings when opening:{warn}" if warn else ""
        self.recover_btn.visible = (self.ctx.store.current is not None
                                    and self.ctx.store.autosave_for(self.ctx.store.current.name) is not None)

    def refresh(self) -> None:
        """List the folder's session files (schema-checked); say why other JSON files are not listed."""
        names, others = self.ctx.store.scan()
        files = tuple(names) or ("(none)",)
        self.others_md.content = ("Not listed (not session files):\n" + "\n".join(
            f"- `{n}`: {why[:160]}" for n, why in others.items())) if others else ""
        cur = self.ctx.store.current.name if self.ctx.store.current is not None else files[0]
        self.files.options = files
        self.files.value = cur if cur in files else files[0]

    def _on_name(self, _) -> None:
        if not self.ctx.applying:
            self.ctx.change(name=self.name.value)

    def _done(self, what: str, path) -> None:
        self.ctx.mark_saved()
        self.msg.content = f"{what} `{path.name}`"
        self.refresh()
        self.ctx.notify(what, str(path.name), color="green", seconds=3.0)

    def _error(self, what: str, e: Exception) -> None:
        self.msg.content = f"**{what} refused:** {e}"
        self.ctx.notify(f"{what} refused", str(e), color="red", seconds=None)

    def save(self) -> None:
        try:
            if self.ctx.store.current is None:
                return self.save_as(self.save_as_name.value)
            p = self.ctx.store.save(self.ctx.session)
        except (ValueError, OSError) as e:
            return self._error("Save", e)
        self._done("Saved", p)

    def save_as(self, name: str) -> None:
        try:
            p = self.ctx.store.save_as(self.ctx.session, name)
        except (ValueError, OSError) as e:
            return self._error("Save as", e)
        self._done("Saved as", p)

    def open(self, name: str) -> None:
        try:
            s = self.ctx.store.open(name)
        except (ValueError, OSError) as e:
            return self._error("Open", e)
        self.ctx.open_session(s)
        self.msg.content = f"Opened `{name}`" + "".join(f"\n- {w}" for w in self.ctx.store.warnings)

    def recover(self) -> None:
        from ..session import load_session
        a = self.ctx.store.autosave_for(self.ctx.store.current.name)
        if a is None:
            return
        try:
            s = load_session(a)
        except ValueError as e:
            return self._error("Recover", e)
        self.ctx.open_session(s, dirty=True)
        self.msg.content = "Recovered the autosaved state; save to keep it."
