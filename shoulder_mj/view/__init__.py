"""What a person looks at: meshcat scenes and self-contained animated pages, report pages,
the glue from results and files to scenes. May import every earlier stage up to ``export``."""
