"""Layer 1, the functional core in plain torch: cameras and rays, encodings, MLPs, fields (:mod:`.fields`, the field
registry), rendering (:mod:`.render`), pixel samplers (:mod:`.pixel_samplers`, their registry) and the model that
puts them together. Imports only :mod:`nerfpipe.core`; knows no params file, no pipeline layout and no scene files."""
