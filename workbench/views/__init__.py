"""Scene views shared by panels (no panel owns them; panels reach them through ``ctx.views``)."""
