"""The line engineer's export: a 1:1 board drawing (DXF and tiled PDF), BOM and fixture table.

- :mod:`core.export.document`: read a layout or saved session, type-checked field by field.
- :mod:`core.export.placement`: hold and mount points of every clip and holder.
- :mod:`core.export.job`: everything one export draws (placements, cable, cut length).
- :mod:`core.export.fixture_table`: ``fixtures.csv``.
- :mod:`core.export.bom`: ``bom.csv``, the bill of materials.
- :mod:`core.export.title_block`: the title block's lines.
- :mod:`core.export.dxf_writer`: ``board.dxf`` through ezdxf, 1:1 in mm.
- :mod:`core.export.tiles`: the pages' grid, orientation and margins.
- :mod:`core.export.pdf_tiler`: ``board.pdf``, the same drawing tiled 1:1 over A4/A3 pages.
- :mod:`core.export.svg_sheet`: the drawing as one 1:1 SVG sheet (the workbench's download).
- :mod:`core.export.writer`: all four files into one folder, atomically.
"""
