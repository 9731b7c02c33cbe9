"""The interactive demo page: ``m2l demo`` (Gradio, the ``demo`` extra)."""
