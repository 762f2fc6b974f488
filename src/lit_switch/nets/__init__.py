"""Plain nn.Modules: MLPs, the LSTM skill encoder, decoders."""
