"""The MuJoCo side: element names, the model index, the MJCF builder (MjSpec), the contact
sensors and samples, and the plant for one robot beside its batched twin."""
