# The two protocols (data/protocol.py): which target demos a fine-tuning reads and which episodes an
# evaluation plays. Every choice (budgets, thresholds, windows, the Switch variant declared) is made on
# the development protocol; the test protocol is read only by make paper's final tables.
protocol: development    # development: the dataset's targets-<task> demos (the expert's custom-target stream for other
                         # sequences) and evaluate.stream's episodes | test: held-out demos and episodes from seed streams
                         # of their own (make paper's final tables)
test_seed: 0             # protocol=test: the base of the held-out demos' and episodes' seeds (make paper: paper.seed)
demo_index: 0            # the fine-tuning reads the protocol's demos[demo_index : demo_index + demos] (a run's own demo)
pretrain_seed: null      # seeds the pretraining fits; null: seed, versions under @pretrained | N: a pretraining of its
                         # own, versions under @pretrained-p<N>, and fine-tunings from them under ...-p<N>
